# shems-study calibrate: the best fit to paper-table1 (7 of 8 fits within 2 % of every target in the time domain); rotational weighting none; tracks independent.
# shems-sim --params this file runs fuzzy3 with the fitted input scales; for fuzzy9 add --law fuzzy9 --set z_scale=... --set v_scale=... with the law values below; evaluate with shems-rms --rotational-weighting none.
body:
  m_b: 1088.6047594594868
  I_by: 1341.5111738788144
  I_bx: 799.999982923041
geometry:
  a: 1.1485451833649982
  b: 1.5557156734753748
  B_f: 1.4585543474248401
  B_r: 1.4640567107896185
unsprung:
  m_f: 36.39624091078208
  m_r: 36.272579465888036
suspension:
  k_sf: 16003.850207760293
  k_sr: 14424.033580916364
  c_sf: 1067.987547437889
  c_sr: 894.2447314823255
tyre:
  k_t: 177775.60199859057
engine:
  m_e: 182.40468894628214
  I_ey: 12.031818912249381
  I_ex: 8.316562446807342
  x: 0.9908676198506017
mounts:
  k_en: 144699.53652423056
  c_en: 382.1123209710445
  c_semi_max: 2000.0
excitation:
  m_c: 0.45017571705816395
  r: 0.04300232382888326
  lam: 0.2900179061896903
  l: 0.049986840971225265
  M_e: 119.53914078565683
road:
  n_min: 0.049999996924616194
  n_max: 2.8232599611705123
  track_coherence: independent
law:
  name: fuzzy3
  z_scale: 0.0018
  v_scale: 0.11
