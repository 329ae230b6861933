# The comfort law's defaults (shems_controller.laws.ComfortLaw reads this file), as shems-study tune found them
# in two stages:
#
#   launch_scripts/tune_comfort.sh      # = two runs of shems-study tune --law comfort
#       --limit a_wb=0 --limit a_wphi=1 --limit a_wtheta=1
#       --train-seeds 1-4 --test-seeds 5-6 --duration 5 --objective a_wb --optimizer-seed 1
#     stage 1 (OUT/stage1):
#       --vary law.front_window_center=60:100 --vary law.front_window_half_width=0:20
#       --vary law.rear_window_center=60:100 --vary law.rear_window_half_width=0:20 --vary law.window_ramp=0:15
#       --vary law.cap_speed=90:130 --vary law.cap_ramp=0:30 --vary law.cap_damping=0:1
#       --grid road.speed_kmh=40,45,...,130 --maxiter 8 --popsize 4
#     stage 2 (OUT), the cap alone from stage 1's windows and ramp:
#       --settings OUT/stage1/tuned.yaml
#       --vary law.cap_speed=90:130 --vary law.cap_ramp=0:30 --vary law.cap_damping=0:1
#       --grid road.speed_kmh=90,95,...,130 --maxiter 10 --popsize 5
#
# on training conditions only (class C road, 1780 rpm, training seeds 1-4). Stage 1: 19 speeds, 76 training
# cases, 289 settings evaluated, 1240 s on two shared cores; mean a_wb 0.698988 m/s^2, the largest training changes
# against passive a_wb +0.000 %, a_wphi +0.839 %, a_wtheta +0.102 %. Its cap did not converge (at 105 km/h it
# allowed 765 N s/m where the spectral prediction finds pitch within +1 % up to ~1625). Stage 2: 9 speeds, 36
# training cases, 166 settings evaluated, 204 s; mean a_wb on them 0.858166 m/s^2 (stage 1's cap: 0.868647),
# the largest training changes against passive a_wb -6.070 %, a_wphi +0.984 %, a_wtheta +0.019 %. The values
# below are copied from stage 2's tuned.yaml (2026-12-22; the five window values are stage 1's, the three cap
# values stage 2's), stage 2 run alone by `launch_scripts/tune_comfort.sh --stage1 STAGE1/tuned.yaml` from the
# earlier stage 1 run (the same command; stage 1 takes ~20 min).
# window_damping (0: c_min, the passive law) and outside_damping (1: c_max) are not tuned, see the script.
# Front pair (mounts 1, 4) passive from 66.3 to 92.8 km/h, rear pair (2, 3) from 64.2 to 86.9 km/h; each ramps to
# c_max over the next 3.3 km/h on both sides. Both pairs capped above 95.6 km/h: the cap falls linearly to 0.209
# of the range (417 N s/m on the shipped mounts) at 112.6 km/h and stays there.
# Stage 1 without --limit a_wb=0 (mean a_wb 0.694488, but 2 % worse than passive at 70 km/h by the spectral
# prediction) was set aside on round 1's test conditions, now the validation set (comfort_study.VALIDATION_CONDITIONS,
# seeds 7-10): 1.2 % worse than passive at 73 km/h, where this one is passive.
law:
  name: comfort
  front_window_center: 79.5624525998829
  front_window_half_width: 13.269881560578568
  rear_window_center: 75.52643343249116
  rear_window_half_width: 11.32675231377114
  window_ramp: 3.29477331395129
  cap_speed: 95.57499533656889
  cap_ramp: 17.039820999111434
  cap_damping: 0.20861973295571112
  window_damping: 0.0
  outside_damping: 1.0
