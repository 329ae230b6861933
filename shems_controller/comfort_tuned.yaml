# The comfort law's defaults (shems_controller.laws.ComfortLaw reads this file), as shems-study tune found them:
#
#   launch_scripts/tune_comfort.sh      # = shems-study tune --law comfort
#       --vary law.window_center=50:110 --vary law.window_half_width=0:30 --vary law.window_damping=0:1
#       --grid road.speed_kmh=40,45,...,130 --train-seeds 1-4 --test-seeds 5-6 --duration 5
#       --objective a_wb --maxiter 6 --popsize 5 --optimizer-seed 1 --out runs/tune_comfort
#
# on training conditions only (class C road, 1780 rpm, 19 speeds; 76 training cases, 106 settings evaluated,
# 454 s on two loaded cores; training objective: mean a_wb 0.66334 m/s^2). The three values below are copied
# from its runs/tune_comfort/tuned.yaml (2026-12-22). outside_damping is not tuned: 1 (c_max), see the script.
# Low damping from 69.5 to 87.6 km/h (window_center -/+ window_half_width), 0.098 of the range there
# (197 N s/m with the shipped [0, 2000] N s/m), c_max elsewhere.
law:
  name: comfort
  window_center: 78.5236792210944
  window_half_width: 9.068809912706232
  window_damping: 0.09834114521103388
  outside_damping: 1.0
