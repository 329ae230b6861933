# shems-study calibrate: the best fit to paper-table1 (7 of 8 fits within 2 % of every target in the time domain); rotational weighting none; tracks independent.
# shems-sim --params this file runs fuzzy3 with the fitted input scales; for fuzzy9 add --law fuzzy9 --set z_scale=... --set v_scale=... with the law values below; evaluate with shems-rms --rotational-weighting none.
body:
  m_b: 1088.5997972547132
  I_by: 1341.5285536000579
  I_bx: 799.9999825204821
geometry:
  a: 1.1485410376087117
  b: 1.5557121084895955
  B_f: 1.4585563930041827
  B_r: 1.4640577592396062
unsprung:
  m_f: 36.39697220606385
  m_r: 36.272726237136844
suspension:
  k_sf: 16003.926705822149
  k_sr: 14423.606175478151
  c_sf: 1067.937671480831
  c_sr: 894.2557259656975
tyre:
  k_t: 177781.94934663127
engine:
  m_e: 182.4049214225018
  I_ey: 12.031827884433627
  I_ex: 8.316525953584943
  x: 0.9908697418321012
mounts:
  k_en: 144699.79897911946
  c_en: 382.1118391180068
  c_semi_max: 2000.0
excitation:
  m_c: 0.4501757040407218
  r: 0.04300232363605698
  lam: 0.29001790491779617
  l: 0.04998684216798065
  M_e: 119.53915707831467
road:
  n_min: 0.04999999685275123
  n_max: 2.8232637628939163
  track_coherence: independent
law:
  name: fuzzy3
  z_scale: 0.0018
  v_scale: 0.11
