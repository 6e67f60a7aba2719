# MoveBucket policy, our best variant (az_manipulator/policies/bucket/).
# Every bucket is hugged: both hands horizontal, pointing at it from its two sides, pressed
# against the wall just under the lip (a slipping bucket still hangs on the hands by its lip),
# lifted by the height actuator, carried over the platform, set down, let go. Pinching a thin rim
# from above slipped in this simulator (1 of 12 episodes with exact geometry; the hug: 40 of 40).
# A slip (rim seen below where the hands hold it) lets go and hugs again.
variant: default
perception:
  min_z_m: 0.12                # above the platform's top (0.1 m)
  max_z_m: 1.2
  max_range_m: 2.5
  cluster_cell_m: 0.04
  min_points: 40
  outer_face_band_m: 0.012
  lip_max_depth_m: 0.14
  clutter_sectors: 24
  clutter_radial_m: 0.05
  clutter_below_m: 0.04
  clutter_above_m: 0.06
  rim_face_tol_m: 0.006
  rim_min_sectors: 6           # a rim is seen nearly all round; a handle over the bucket in 2-4 directions
  upright_max_centre_share: 0.15  # an open top is hollow: a lying bucket's top strip puts 25-28 % there
                               # (a folded handle lies along the rim: its arc is as wide as the rim)
belief:
  smoothing: 0.5
  gate_m: 0.1
  held_reference: hands        # a heavy bucket bends the arms before it rises: not a slip
decision:
  hold: hug_all                # every bucket is hugged (see above)
hug:
  hold_distance_m: 0.58        # the body column stays clear of the platform's corners (0.42 m out)
  below_lip_m: 0.04
  lip_default_m: 0.1
  pre_clearance_m: 0.1
  wall_thickness_m: 0.008
  squeeze_m: 0.03              # the rim fit reads thick rims ~1 cm wide inside: still >= 2 cm of squeeze
  squeeze_steps: 12
  pos_tol_m: 0.01
  rot_tol_rad: 0.08
grasp:
  hold_distance_m: 0.55
  depth_m: 0.015
  radial_offset_m: 0.01
  pre_height_m: 0.08
  close_steps: 10
  clutter_per_point: 0.05
  turn_per_rad: 1.0
  pos_tol_m: 0.01
  rot_tol_rad: 0.08
reach:
  seed_height_m: 0.3
  base_m: 0.02
  yaw_rad: 0.05
  height_m: 0.02
  arm_rad: 0.08
  close_at_rad: 0.05
lift:
  height_m: 0.2
  reached_m: 0.02
  slip_m: 0.06                 # the bucket slipped: its rim seen this far below where the hands hold it ...
  slip_top_m: 0.03             # ... and the top of its points this far down with it: with the rim hidden by the arms,
                               # a lifted real bucket's foot ring read as its rim (34 cm below), its top seen at most
                               # 2.2 cm off; a real slip's first estimate over 6 cm had its top 4.8 cm down
carry:
  speed_m_s: 0.35
  slow_gain_per_s: 1.5
  min_speed_m_s: 0.02
  stop_m: 0.03
set_down:
  clearance_m: 0.005
  reached_m: 0.01
  settle_steps: 1                # ticks at the bottom beyond the first before letting go (2 in all)
release:
  open_steps: 8
  raise_m: 0.08
  back_off_m: 0.2
  back_off_speed_m_s: 0.3
  back_off_slow_gain_per_s: 3.0
  reached_m: 0.03
  open_arm_rad: 0.1
  hug_retreat: straight        # each hand straight out from the wall, arm-only IK (to the pre-hug joints,
                               # a real bucket's right hand swept its wall and dragged it 4 cm, then 6 more)
  retreat_clear_m: 0.05
done:
  tolerance_m: 0.2
  on_platform_tol_m: 0.04
  upright_views: 5            # ... and upright (a hollow ring) in one of the last 5 estimates ...
  upright_radius_tol: 0.25    # ... its radius within 25 % of the first upright rim's: a real bucket lying on its side
                              # passed the ring test, its fitted rim's radius 0.07 m (standing: 0.133 m)
  max_attempts: 3
budgets:
  see_steps: 10
  reach_steps: 60
  hold_steps: 30
  lift_steps: 30
  carry_steps: 120
  set_down_steps: 30
  release_steps: 30
control:
  yaw_kp: 3.0
  yaw_ki: 0.0
