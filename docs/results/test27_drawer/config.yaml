base: default
motion:
  replan_rot_rad: 0.1
