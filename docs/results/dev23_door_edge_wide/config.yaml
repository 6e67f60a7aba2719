base: default
door:
  edge_grip: true
  thin_pinch_m: 0.0
  edge_max_rad: 3.2
