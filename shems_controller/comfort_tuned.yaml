# placeholder until the tuning has run
law:
  name: comfort
  front_window_center: 80.0
  front_window_half_width: 8.0
  rear_window_center: 73.0
  rear_window_half_width: 2.0
  window_ramp: 5.0
  window_damping: 0.0
  outside_damping: 1.0
