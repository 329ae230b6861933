# shems-study calibrate: the best fit to paper-table1 (7 of 8 fits within 2 % of every target in the time domain); rotational weighting none.
# shems-sim --params this file runs fuzzy3 with the fitted input scales; for fuzzy9 add --law fuzzy9 --set z_scale=... --set v_scale=... with the law values below; evaluate with shems-rms --rotational-weighting none.
body:
  m_b: 1088.6047585279375
  I_by: 1341.5111764080968
  I_bx: 799.999982922894
geometry:
  a: 1.1485451827171924
  b: 1.555715672903143
  B_f: 1.4585543476797531
  B_r: 1.4640567109564095
unsprung:
  m_f: 36.39624104470336
  m_r: 36.27257948741089
suspension:
  k_sf: 16003.850228092673
  k_sr: 14424.033496182157
  c_sf: 1067.987539834899
  c_sr: 894.2447329860241
tyre:
  k_t: 177775.60301765508
engine:
  m_e: 182.4046889821934
  I_ey: 12.031818913745312
  I_ex: 8.316562441035952
  x: 0.9908676201783098
mounts:
  k_en: 144699.5365593683
  c_en: 382.1123208761811
  c_semi_max: 2000.0
excitation:
  m_c: 0.45017571705645254
  r: 0.043002323828857776
  lam: 0.29001790618951023
  l: 0.0499868409713775
  M_e: 119.5391407870121
road:
  n_min: 0.04999999692459428
  n_max: 2.8232599616853413
law:
  name: fuzzy3
  z_scale: 0.0018
  v_scale: 0.11
