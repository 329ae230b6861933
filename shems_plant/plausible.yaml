# Declared uncertainty of shems: every parameter the paper (Tan, Quynh, Hien 2023) does not give, with the range a
# front-engined passenger car plausibly takes and the reason or source. The nominal value of each is the shipped
# default (defaults.yaml); `shems-study calibrate` varies the `parameters` and `law` entries inside these ranges
# and never outside them. SI units as in defaults.yaml.
#
# What the paper gives (so not listed): the model's structure (eqs. 1-11: 10 DOF, four mounts, no tyre damping,
# hence tyre.c_t = 0), the scenario (1780 rpm, 76.6 km/h), the road model (ISO 8608 with w = 2, eq. 12) and the
# laws' rule tables (Tables 1 and 2). Its vehicle and engine data are those of its ref. [12], which is not public.
parameters:
  body.m_b:     {range: [800.0, 1800.0], reason: "sprung mass without engine: kerb mass 1.1-2.1 t of compact to large cars less engine and unsprung masses"}
  body.I_by:    {range: [1000.0, 3500.0], reason: "body pitch inertia: radius of gyration 1.1-1.4 m (about 0.4-0.6 a b m_b, Gillespie, Fundamentals of Vehicle Dynamics)"}
  body.I_bx:    {range: [250.0, 800.0], reason: "body roll inertia: radius of gyration 0.5-0.7 m for 1.4-1.6 m tracks"}
  geometry.a:   {range: [0.95, 1.35], reason: "CG to front axle: 52-62 % front static load on 2.4-2.9 m wheelbases (front-engined)"}
  geometry.b:   {range: [1.30, 1.70], reason: "CG to rear axle, with a: wheelbases 2.4-2.9 m of compact to mid-size cars"}
  geometry.B_f: {range: [1.40, 1.62], reason: "front track of passenger cars"}
  geometry.B_r: {range: [1.40, 1.62], reason: "rear track of passenger cars"}
  unsprung.m_f: {range: [28.0, 60.0], reason: "per front corner: wheel, tyre, hub, brake, half shaft and strut share (light alloy to heavy steel)"}
  unsprung.m_r: {range: [22.0, 55.0], reason: "per rear corner, with or without a driven axle"}
  suspension.k_sf: {range: [16000.0, 45000.0], reason: "front wheel rate: ride frequencies 1.0-1.6 Hz of passenger cars"}
  suspension.k_sr: {range: [13000.0, 42000.0], reason: "rear wheel rate: ride frequencies 1.0-1.7 Hz"}
  suspension.c_sf: {range: [900.0, 3500.0], reason: "front damping at the wheel: 0.15-0.45 of critical of the quarter car"}
  suspension.c_sr: {range: [700.0, 3000.0], reason: "rear damping at the wheel: 0.15-0.45 of critical"}
  tyre.k_t:     {range: [150000.0, 300000.0], reason: "radial stiffness of 175/70 R13 to 235/45 R18 tyres at nominal pressure"}
  engine.m_e:   {range: [120.0, 260.0], reason: "powertrain (engine and gearbox) of three- to six-cylinder engines"}
  engine.I_ey:  {range: [6.0, 25.0], reason: "powertrain pitch inertia about its CG (published mount-system data 6-20 kg m^2)"}
  engine.I_ex:  {range: [4.0, 18.0], reason: "powertrain roll inertia about the crank-parallel axis"}
  engine.x:     {range: [0.70, 1.30], reason: "engine CG ahead of the body CG: between the CG and slightly ahead of the front axle"}
  mounts.k_en:  {range: [80000.0, 300000.0], reason: "per mount: engine bounce 6-13 Hz on four mounts (isolation above idle, below wheel hop)"}
  mounts.c_en:  {range: [100.0, 1500.0], reason: "passive hydraulic mount damping at low frequency (loss angle 10-45 deg near the notch)"}
  mounts.c_semi_max: {range: [1000.0, 4000.0], reason: "upper limit of the controllable damping: magneto-/electro-rheological and switchable mounts reach 1-4 kN s/m"}
  excitation.m_c: {range: [0.30, 0.65], reason: "reciprocating mass per piston (piston, pin, rings, 1/3 of the rod) of 1.2-2.5 l four-cylinder engines"}
  excitation.r:   {range: [0.036, 0.048], reason: "crank radius: strokes 72-96 mm"}
  excitation.lam: {range: [0.25, 0.34], reason: "crank radius over rod length of passenger car engines"}
  excitation.l:   {range: [0.0, 0.12], reason: "engine CG to the centre line of cylinders 2 and 3 (eq. 15); 0 for a CG on it"}
  excitation.M_e: {range: [40.0, 220.0], reason: "mean torque at 1780 rpm, part to full load of 1.2-2.5 l engines"}
  road.n_min:   {range: [0.005, 0.05], reason: "eq. 12 leaves n1 open: ISO 8608's band starts at 0.011 cycle/m; 0.005-0.05 spans the choices of published road generators"}
  road.n_max:   {range: [1.0, 4.0], reason: "eq. 12 leaves n2 open: ISO 8608's band ends at 2.83 cycle/m; a tyre's contact patch filters above ~3 cycle/m"}
# Fuzzy input scales: the paper gives the rules (Tables 1, 2) but not the universes of z_n and z_n'. Keyed as the
# law settings of the study (law.<setting>); the same value applies to fuzzy3 and fuzzy9 (one controller design).
law:
  law.z_scale: {range: [0.0005, 0.006], reason: "relative displacement at which the input saturates: 1-10 times the r.m.s. mount stroke (0.6 mm on the nominal car)"}
  law.v_scale: {range: [0.03, 0.35], reason: "relative velocity at which the input saturates: 1-10 times the r.m.s. mount velocity (0.037 m/s on the nominal car)"}
# Not varied, with the reason.
fixed:
  road.road_class: "not given by the paper; class C kept: a class scales every road-driven figure by 2 per class, which the car's data already span (the fit would otherwise trade the class against the masses)"
  road.w: "ISO 8608's waviness 2, the standard the paper cites"
  road.speed_kmh: "given: 76.6 km/h"
  excitation.rpm: "given: 1780 rpm"
  tyre.c_t: "the paper's model has no tyre damping (eqs. 7-10)"
  engine.y: "an engine on the centre line keeps the model's left/right symmetry, which the paper's equations assume"
  mounts.x: "a symmetric layout of four mounts; its size acts as the engine inertias do, which are varied"
  mounts.y: "as mounts.x"
  mounts.c_semi_min: "0: the controllable part of the damping adds to the passive c_en (eq. 11)"
# Modelling choices the paper leaves open, with the paper-compatible default first.
options:
  rotational_weighting:
    choices: [We, none]
    reason: "ISO 2631-1 weights rotational seat-back/floor accelerations with We; the paper says 'weighted' for all three but its pitch/roll ratios to a_wb (1.51, 1.33) point to unweighted rotational figures"
  road.track_coherence:
    choices: [independent, isotropic, identical]
    reason: "eq. 12 gives one profile and says nothing of the other track; independent phases were the model's choice; a real road's tracks are coherent at wavelengths long against the track (the isotropic surface of Dodds and Robson 1973, no free parameter, is the standard model); identical tracks feed no roll, so cannot give the paper's roll figure, and are not fitted"
