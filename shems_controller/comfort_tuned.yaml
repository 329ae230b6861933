# The comfort law's defaults (shems_controller.laws.ComfortLaw reads this file), as shems-study tune found them:
#
#   launch_scripts/tune_comfort.sh      # = shems-study tune --law comfort
#       --vary law.front_window_center=60:100 --vary law.front_window_half_width=0:20
#       --vary law.rear_window_center=60:100 --vary law.rear_window_half_width=0:20 --vary law.window_ramp=0:15
#       --grid road.speed_kmh=40,45,...,130 --train-seeds 1-4 --test-seeds 5-6 --duration 5
#       --objective a_wb --maxiter 6 --popsize 4 --optimizer-seed 1 --out runs/tune_comfort
#
# on training conditions only (class C road, 1780 rpm, 19 speeds; 76 training cases, 141 settings evaluated,
# 700 s on two loaded cores; training objective: mean a_wb 0.662826 m/s^2, round 1's single window 0.66334).
# The five values below are copied from its runs/tune_comfort/tuned.yaml (2026-12-22). window_damping (0: c_min,
# the passive law) and outside_damping (1: c_max) are not tuned, see the script.
# Front pair (mounts 1, 4) passive from 68.1 to 94.6 km/h, rear pair (2, 3) from 73.3 to 79.6 km/h; each ramps
# to c_max over the next 4.5 km/h on both sides.
law:
  name: comfort
  front_window_center: 81.36474449973389
  front_window_half_width: 13.215218167162973
  rear_window_center: 76.45557706073063
  rear_window_half_width: 3.1670099382264123
  window_ramp: 4.465243325711194
  window_damping: 0.0
  outside_damping: 1.0
