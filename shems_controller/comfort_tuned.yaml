# The comfort law's defaults (shems_controller.laws.ComfortLaw reads this file), as shems-study tune found them:
#
#   launch_scripts/tune_comfort.sh      # = shems-study tune --law comfort
#       --vary law.front_window_center=60:100 --vary law.front_window_half_width=0:20
#       --vary law.rear_window_center=60:100 --vary law.rear_window_half_width=0:20 --vary law.window_ramp=0:15
#       --vary law.cap_speed=90:130 --vary law.cap_ramp=0:30 --vary law.cap_damping=0:1
#       --limit a_wphi=1 --limit a_wtheta=1
#       --grid road.speed_kmh=40,45,...,130 --train-seeds 1-4 --test-seeds 5-6 --duration 5
#       --objective a_wb --maxiter 8 --popsize 4 --optimizer-seed 1 --out runs/tune_comfort
#
# on training conditions only (class C road, 1780 rpm, 19 speeds; 76 training cases, 289 settings evaluated,
# 1206 s on two cores shared with other jobs; training objective: mean a_wb 0.694488 m/s^2 with no limit broken,
# the largest training changes against passive a_wphi +0.972 %, a_wtheta +0.102 %). The eight values below are
# copied from its runs/tune_comfort/tuned.yaml (2026-12-22). window_damping (0: c_min, the passive law) and
# outside_damping (1: c_max) are not tuned, see the script.
# Front pair (mounts 1, 4) passive from 74.1 to 76.3 km/h, rear pair (2, 3) from 79.2 to 83.8 km/h; each ramps
# to c_max over the next 12.6 km/h on both sides. Both pairs capped above 98.8 km/h: the cap falls linearly to
# 0.207 of the range (415 N s/m on the shipped mounts) at 111.9 km/h and stays there.
law:
  name: comfort
  front_window_center: 75.1995031495009
  front_window_half_width: 1.094829006879749
  rear_window_center: 81.49118141142924
  rear_window_half_width: 2.3297697640815374
  window_ramp: 12.571619904301457
  cap_speed: 98.84076387692798
  cap_ramp: 13.048975479497955
  cap_damping: 0.20749498173940217
  window_damping: 0.0
  outside_damping: 1.0
