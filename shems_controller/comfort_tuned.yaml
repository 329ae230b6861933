# The comfort law's defaults (shems_controller.laws.ComfortLaw reads this file), as shems-study tune found them:
#
#   launch_scripts/tune_comfort.sh      # = shems-study tune --law comfort
#       --vary law.front_window_center=60:100 --vary law.front_window_half_width=0:20
#       --vary law.rear_window_center=60:100 --vary law.rear_window_half_width=0:20 --vary law.window_ramp=0:15
#       --vary law.cap_speed=90:130 --vary law.cap_ramp=0:30 --vary law.cap_damping=0:1
#       --limit a_wb=0 --limit a_wphi=1 --limit a_wtheta=1
#       --grid road.speed_kmh=40,45,...,130 --train-seeds 1-4 --test-seeds 5-6 --duration 5
#       --objective a_wb --maxiter 8 --popsize 4 --optimizer-seed 1 --out runs/tune_comfort
#
# on training conditions only (class C road, 1780 rpm, 19 speeds; 76 training cases, 289 settings evaluated,
# 1240 s on two cores shared with other jobs; training objective: mean a_wb 0.698988 m/s^2 with no limit
# broken: the largest training changes against passive a_wb +0.000 %, a_wphi +0.839 %, a_wtheta +0.102 %). The eight
# values below are copied from its tuned.yaml (2026-12-22). window_damping (0: c_min, the passive law) and
# outside_damping (1: c_max) are not tuned, see the script.
# Front pair (mounts 1, 4) passive from 66.3 to 92.8 km/h, rear pair (2, 3) from 64.2 to 86.9 km/h; each ramps to
# c_max over the next 3.3 km/h on both sides. Both pairs capped above 91.1 km/h: the cap falls linearly to 0.183
# of the range (366 N s/m on the shipped mounts) at 109.5 km/h and stays there.
# The same tuning without --limit a_wb=0 (mean a_wb 0.694488, but 2 % worse than passive at 70 km/h by the spectral
# prediction) was set aside on round 1's test conditions, now the validation set (comfort_study.VALIDATION_CONDITIONS,
# seeds 7-10): 1.2 % worse than passive at 73 km/h, where this one is passive.
law:
  name: comfort
  front_window_center: 79.5624525998829
  front_window_half_width: 13.269881560578568
  rear_window_center: 75.52643343249116
  rear_window_half_width: 11.32675231377114
  window_ramp: 3.29477331395129
  cap_speed: 91.14802298741562
  cap_ramp: 18.31778068670347
  cap_damping: 0.18311088003474085
  window_damping: 0.0
  outside_damping: 1.0
