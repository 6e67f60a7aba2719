# OpenCabinetDoor, the seed paper's tree: pre-grasp -> grasp -> close -> drive the base diagonally
# back and away from the hinge side while checking "open" -> once ajar, let go, go round the free
# edge and pry the door with the base. Everything not below is as in default.yaml.
base: default
variant: paper
handle:
  min_steps: 10               # the seed's wait: 50 points or 10 steps in view
  cluster_cell_m: null        # the seed took the handle mask as one handle
look:
  search: hold                # the seed waits where it stands
  wait_steps: 10
grasp:
  sampler: axis_aligned     # the seed's grasps (centres along the handle, closing across it)
  clearance:
    check: false             # the seed never tests whether the hand fits
  width_trim_pct: 0.0         # the full span of the points
  grip_standoff_m: null       # the seed centred its grasps on the whole handle mask
  preshape_margin_m: null     # the seed reached every grasp with the fingers fully open
  style: pinch                # the seed: an antipodal grasp, pads on the handle's middle
  knob_closing: vertical      # the seed had no preference: the start wrist roll
motion:
  grasp_arm_only: false       # the seed: whole-body IK throughout
  replan_rot_rad: 0.0         # (the pre-grasp plan: arm-only grasps only)
  grasp_max_off_line_m: 0.0   # the seed's grasp ran its budget
  yaw_free: true              # ... yaw included
  unjam_m: 0.0                # the seed closed where it stood
  unjam_dragging: false
  blocked_steps: 0            # ... once its grasp's time was up
  pregrasp_stall_steps: 0     # ... and its pre-grasp's
  cartesian_speed_m_s: 0.3    # going round the edge as measured before the real doors
  cartesian_turn_rad_s: 1.5
tree:
  release_at_end: false       # keep holding once open
  hold_where_it_is: false     # ... where the joints were last sent
door:
  hinges: vertical            # the seed's doors all turned about a side edge
  goal_rad: 1.95              # as the seed-faithful tree was measured (default: 0.9 pi)
  swing: base                 # the seed: the base drives diagonally, the arm is frozen, then pries
  max_pull_steps: 80
  pinch_pace: angular         # as default was before the real doors (the base swing reads neither)
  finger_slip: false
  wedge_open_m: 0.0           # the seed held on whatever the fingers did
  pinch_full_width_m: 0.0     # the seed's pace whatever the width
  weak_pinch_to_push: false
  lift_at_pinch_pace: false   # the seed's doors all turn about a side edge
  hold_lifted: false
  unseen_from_hand: false     # the seed kept the last reading
  push_pace_rad_s: 0.0
  lever_weight: 0.0           # the seed's ranking (distance from the handle's centre)
  limit_needs_grip: false     # the seed took any stall past its angle for the limit
  push_out_m: 0.10
  push_inset_m: 0.06          # as the seed-faithful tree was measured (default: the whole hand on the back face)
  push_min_radius_fraction: 0.0
  push: base                  # the seed: pry with the base, arm frozen
  push_lead_m: 0.0            # (the seed's lead: an angle)
  push_min_gap_m: 0.0         # the seed pried past its ajar angle alone
  arc_arm_only_rad: 0.0       # (arc only; the seed swings with the base)
  weak_pinch_arm_only: false
  limit_needs_reach: false    # the seed's stall test
  edge_grip: false            # the seed only pried a door past its ajar angle
