# Default vehicle and scenario of shems (SI units, angles in radians).
# The paper's parameter source (its ref. [12], a master thesis) is not public: these values describe a
# typical front-engined mid-size passenger car and are a documented assumption, not the paper's data.
# Coordinates: x forward, y left, z up, from the body centre of gravity (CG).
# A user file overrides any subset; every value must lie in the physical envelope of
# shems_plant/plausibility.py (e.g. masses 1e-3..1e6 kg), and the step must resolve the excitation:
# 2 rpm/60 and n_max * speed at most 1/(10 step) (200 Hz here). Numbers may be written 1e-3 (YAML 1.2).
body:                     # sprung mass without the engine
  m_b: 1150.0             # kg; ~1.5 t kerb mass less engine (180 kg) and unsprung masses (150 kg)
  I_by: 2000.0            # kg m^2, pitch; radius of gyration ~1.3 m, ~0.5 a b m_b as usual for sedans
  I_bx: 500.0             # kg m^2, roll; radius of gyration ~0.66 m for a 1.5 m track
geometry:
  a: 1.10                 # m, CG to front axle; 58 % front static load with the engine, a front-engined car
  b: 1.50                 # m, CG to rear axle; wheelbase 2.60 m
  B_f: 1.50               # m, front track
  B_r: 1.50               # m, rear track
unsprung:
  m_f: 40.0               # kg per front corner (wheel, hub, brake, half shaft, strut share)
  m_r: 35.0               # kg per rear corner
suspension:               # per corner, at the wheel
  k_sf: 28000.0           # N/m; front ride frequency ~1.3 Hz
  k_sr: 22000.0           # N/m; rear slightly softer (flat-ride tuning)
  c_sf: 2000.0            # N s/m; ~0.3 of critical for the front quarter car
  c_sr: 1400.0            # N s/m; ~0.25 of critical for the rear quarter car
tyre:
  k_t: 200000.0           # N/m, radial stiffness of a 205/55 R16 class tyre
  c_t: 0.0                # N s/m, tyre damping neglected (as in the paper's model)
engine:                   # powertrain as one rigid body on four mounts
  m_e: 180.0              # kg, four-cylinder engine with gearbox
  I_ey: 12.0              # kg m^2, pitch about the engine CG
  I_ex: 8.0               # kg m^2, roll about the crankshaft-parallel axis
  x: 1.00                 # m, engine CG ahead of the body CG (between CG and front axle)
  y: 0.00                 # m, engine CG on the centre line
mounts:                   # mount n = 1..4, positions from the engine CG (paper eqs. 2, 3 signs)
  x: [0.30, -0.30, -0.30, 0.30]   # m: mounts 1 and 4 ahead of the engine CG
  y: [0.25, 0.25, -0.25, -0.25]   # m: mounts 1 and 2 on the left
  k_en: 150000.0          # N/m per mount; engine bounce ~9 Hz, above wheel hop isolation needs
  c_en: 400.0             # N s/m per mount, passive hydraulic damping (PHEMs) at low frequency
  c_semi_min: 0.0         # N s/m, lower limit of the controllable damping (eq. 11)
  c_semi_max: 2000.0      # N s/m, upper limit of the controllable damping
excitation:               # engine excitation, eqs. (13)-(15)
  m_c: 0.45               # kg, reciprocating mass per piston
  r: 0.043                # m, crank radius (86 mm stroke)
  lam: 0.29               # lambda = r / connecting-rod length
  l: 0.05                 # m, engine CG to the centre line of cylinders 2 and 3
  M_e: 120.0              # N m, mean engine torque
  rpm: 1780.0             # 1/min, crank speed of the paper's scenario
road:                     # ISO 8608 roughness, eq. (12)
  road_class: C           # Gd(n0) = 256e-6 m^3 (geometric mean of class C)
  n0: 0.1                 # cycle/m, reference spatial frequency of ISO 8608
  w: 2.0                  # waviness exponent of ISO 8608
  n_min: 0.011            # cycle/m, lowest spatial frequency (wavelength 91 m)
  n_max: 2.83             # cycle/m, highest spatial frequency (wavelength 0.35 m)
  n_harmonics: 400        # number of uniform intervals N of eq. (12)
  speed_kmh: 76.6         # km/h, vehicle speed of the paper's scenario
  # left/right tracks (the paper does not say): independent phases (the model's choice so far; fully incoherent),
  # identical (fully coherent: no roll input), or isotropic (coherence of an isotropic surface, Dodds and Robson
  # 1973: 1 at long wavelengths, falling with wavelength / track; no free parameter)
  track_coherence: independent
simulation:
  control_period: 0.001   # s, damping command period (1 kHz controller)
  step: 0.0005            # s, integration step; must divide the control period
  duration: 10.0          # s
  seed: 1                 # seed of the road's random phases
