# MoveBucket as the seed paper describes it: test the rim's thickness; thin -> base in front, both
# grippers on the rim (opposite sides), lift by raising the body, drive to the platform, release;
# thick -> hug. The paper's PID gains, no re-grasp. Phases end on observed conditions (the 2021
# code ran them on step counters). Everything not below is as in default.yaml.
base: default
variant: paper
perception:
  rim_min_sectors: 0           # the seed's rim: the highest slice full enough
belief:
  held_reference: height_actuator  # the seed's: the rim rises with the body
lift:
  slip_top_m: null            # the rim alone tells a slip
decision:
  hold: grasp_thin_rims       # thin rim -> grasp with both grippers, thick -> hug
release:
  hug_retreat: joints         # the seed opens the arms back to where they came from
done:
  upright_views: 0            # the seed checks height and place only
  upright_radius_tol: null
  max_attempts: 1             # the paper has no re-grasp branch
control:
  yaw_kp: null                # the paper's gains (configs/control_default.yaml)
  yaw_ki: null
