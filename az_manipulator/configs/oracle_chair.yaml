# Privileged PushChair oracle (az_manipulator/sim/oracles/chair.py): the PushChair policy's
# parameters of `base_variant`, with the overrides below (section -> field -> value).
base_variant: default
overrides:
  carry:
    max_tilt_rad: 0.14   # the true seat tilt has no fit noise: abort only near the task's 0.157 limit
    speed_m_s: 0.35      # a true centre needs less of a slow, careful carry (0.45 tips chairs)
    slow_gain_per_s: 2.0
