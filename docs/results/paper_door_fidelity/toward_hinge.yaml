base: paper
door:
  diagonal_rad: -0.785   # diagnostic: drive back and TOWARD the hinge side (the arc's direction)
