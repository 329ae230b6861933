# The comfort law's defaults (shems_controller.laws.ComfortLaw reads this file), as shems-study tune found them
# in four stages:
#
#   launch_scripts/tune_comfort.sh      # = four runs of shems-study tune --law comfort
#       --limit a_wb=0 --limit a_wphi=1 --limit a_wtheta=1
#       --train-seeds 1-4 --test-seeds 5-6 --duration 5 --objective a_wb --optimizer-seed 1
#     stage 1 (OUT/stage1):
#       --vary law.front_window_center=60:100 --vary law.front_window_half_width=0:20
#       --vary law.rear_window_center=60:100 --vary law.rear_window_half_width=0:20 --vary law.window_ramp=0:15
#       --vary law.cap_speed=90:130 --vary law.cap_ramp=0:30 --vary law.cap_damping=0:1
#       --grid road.speed_kmh=40,45,...,130 --maxiter 8 --popsize 4
#     stage 2 (OUT/stage2), the cap alone from stage 1's windows and ramp:
#       --settings OUT/stage1/tuned.yaml
#       --vary law.cap_speed=90:130 --vary law.cap_ramp=0:30 --vary law.cap_damping=0:1
#       --grid road.speed_kmh=90,95,...,130 --maxiter 10 --popsize 5
#     stage 3 (OUT/stage3), both windows and the ramp on a grid twice as fine, the cap held at stage 2's:
#       --settings OUT/stage2/tuned.yaml
#       --vary law.front_window_center=70:90 --vary law.front_window_half_width=5:20
#       --vary law.rear_window_center=65:85 --vary law.rear_window_half_width=5:20 --vary law.window_ramp=0:8
#       --grid road.speed_kmh=60,62.5,...,100 --maxiter 8 --popsize 4
#     stage 4 (OUT), the front window and the ramp alone, the rear window held at stage 3's:
#       --settings OUT/stage3/tuned.yaml
#       --vary law.front_window_center=70:90 --vary law.front_window_half_width=5:20 --vary law.window_ramp=0:8
#       --grid road.speed_kmh=60,62.5,...,100 --maxiter 10 --popsize 5
#
# on training conditions only (class C road, 1780 rpm, training seeds 1-4). Stage 1: 19 speeds, 76 training cases,
# 289 settings evaluated, 1240 s on two shared cores; mean a_wb 0.698988 m/s^2, the largest training changes
# against passive a_wb +0.000 %, a_wphi +0.839 %, a_wtheta +0.102 %. Its cap did not converge (at 105 km/h it
# allowed 765 N s/m where the spectral prediction finds pitch within +1 % up to ~1625). Stage 2: 9 speeds, 36
# training cases, 166 settings evaluated, 204 s; mean a_wb on them 0.858166 m/s^2 (stage 1's cap: 0.868647), the
# largest training changes against passive a_wb -6.070 %, a_wphi +0.984 %, a_wtheta +0.019 %. Stage 3: 17 speeds,
# 68 training cases, 181 settings evaluated, 493 s beside a test run; mean a_wb 0.636952 m/s^2 on them. Stage 4:
# 166 settings, 449 s; mean a_wb 0.636329, the largest training changes against passive a_wb +0.000 %, a_wphi
# +0.419 %, a_wtheta +0.039 %. By the spectral prediction (class C, 1780 rpm) the law is now within 0.6 % of the best
# of 3 x 3 front/rear dampings of 0, 1000, 2000 N s/m at every 2 km/h of 60-100 km/h (0.51 % at 80 km/h, 0.55 %
# at 100, where the cap holds pitch), where stage 2's windows lost up to 4.6 % (0.4-4.6 % at 64-68 and 80-94 km/h). The values below are stage 4's tuned.yaml (2026-12-22; the three cap values are stage
# 2's, the rear window stage 3's; stages 3 and 4 run from the stage 2 settings committed before them).
# window_damping (0: c_min, the passive law) and outside_damping (1: c_max) are not tuned, see the script.
# Front pair (mounts 1, 4) passive from 70.1 to 89.5 km/h, rear pair (2, 3) from 67.1 to 79.7 km/h; each ramps to
# c_max over the next 3.2 km/h on both sides (stage 2's windows: 66.3-92.8 and 64.2-86.9 km/h, ramp 3.3 km/h).
# Both pairs capped above 95.6 km/h: the cap falls linearly to 0.209 of the range (417 N s/m on the shipped
# mounts) at 112.6 km/h and stays there.
# Stage 1 without --limit a_wb=0 (mean a_wb 0.694488, but 2 % worse than passive at 70 km/h by the spectral
# prediction) was set aside on round 1's test conditions, now a validation set (speeds 43 + 15 k km/h, seeds 7-10):
# 1.2 % worse than passive at 73 km/h, where this one is passive.
law:
  name: comfort
  front_window_center: 79.839876029242
  front_window_half_width: 9.697250196253352
  rear_window_center: 73.41604283441424
  rear_window_half_width: 6.312717357816827
  window_ramp: 3.1555050958309434
  cap_speed: 95.57499533656889
  cap_ramp: 17.039820999111434
  cap_damping: 0.20861973295571112
  window_damping: 0.0
  outside_damping: 1.0
