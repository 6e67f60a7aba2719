base: default
door:
  edge_grip: true
