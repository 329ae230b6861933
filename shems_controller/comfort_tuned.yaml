# placeholder until tuned
law:
  name: comfort
  window_center: 77.0
  window_half_width: 8.0
  window_damping: 0.0
  outside_damping: 1.0
