base: default
door:
  edge_grip: true
  crack_speed_rad_s: 0.4
  crack_gap_m: 0.075
  edge_min_gap_m: 0.065
