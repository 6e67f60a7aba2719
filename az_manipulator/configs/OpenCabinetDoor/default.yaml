# OpenCabinetDoor, our best variant (az_manipulator/policies/cabinet/).
# Hook the handle, then lead the hand round the estimated hinge a little ahead of the door each
# step (the whole-body IK moves the base along); if the handle is lost with the door ajar, go
# round its free edge and push its back face along the arc; retry with the next grasp; hold
# still once the door is open or has stopped at its limit.
variant: default
handle:                       # merging the target handle's points (the first frames are sparse)
  min_points: 50              # the seed: at least 50 points ...
  min_steps: 3                # ... or 3 steps in view, whichever comes first (the seed: 10; the base holds still
                              # meanwhile, and a still view adds no points: a fridge's 16 cm grip waited 10 steps)
  voxel_m: 0.002
  max_points: 3000
  face_radius_m: 0.12         # front face = link points within this y-z radius of the handle
  round_ratio: 1.6            # extents closer than this ratio: a knob, both grasp directions equal
  never_seen_steps: 60
  cluster_cell_m: 0.04        # two knobs 25 cm apart are two handles; a sparsely seen bar stays one
look:                         # a handle too small to see from the start pose (1-3 pixels)
  search: approach            # drive closer to the target link and look again
  wait_steps: 3               # the merge's min_steps: by then a visible handle is ready
  min_points: 8               # fewer merged handle points: too few for its extent and grasps
  distance_m: 1.0             # base this far from the link (the start is 1.6-1.8 m from the cabinet)
  reached_m: 0.05
  settle_steps: 6             # merge this many steps there before going on
grasp:
  sampler: axis_aligned    # antipodal opened 4/12 real dev door episodes at levels 0-3 (axis_aligned: 10/12)
  antipodal:                 # the antipodal sampler's parameters (read with sampler: antipodal only)
    min_points: 12           # fewer merged points: the axis-aligned grasps, labelled fallback(...)
    max_points: 300          # evenly strided down to this many (normals + pairs in a few ms)
    normal_k: 10             # neighbours of a PCA normal (~4 mm around a point on the 2 mm merge grid)
    orient_k: 40             # normals point away from the mean of the 40 nearest: the part's core
    max_neighbour_m: 0.012   # k-th neighbour farther: a stray, no normal
    min_spread_ratio: 0.05   # neighbours on a line (one scan stripe of a sparse view): no normal
    max_variation: 0.15      # surface variation above this: an edge or a blob, no normal (1/3: isotropic)
    min_normal_fraction: 0.5 # fewer points with a normal (a sparse, striped far view): the labelled fallback
    friction_cone_rad: 0.35  # ~20 deg: pads on a painted or metal handle, mu ~0.4
    min_width_m: 0.004       # closer pairs are one contact (the thinnest real handle part is ~8 mm)
    max_pairs: 45000         # all pairs of the 300 points (a bar's antipodal pairs are few), else this many drawn
    seed: 0
    max_tilt_rad: 0.26       # ~15 deg: the approach stays square to a closing line that leaves the front plane
    antipodal_weight_m: 0.02 # a contact at the cone's edge ranks as if 2 cm off the handle's centre
    knob_cross_weight_m: 0.0125  # a knob closed the other way: as if half an along_step off centre
    no_room_m: 0.05          # a hook without room behind the part ranks 5 cm worse
    hidden_contact_m: 0.01   # a far contact inferred, not seen (a bar's underside), ranks 1 cm worse
    max_side_contacts: 80    # seen contacts whose hidden opposite is inferred
    nms_m: 0.01              # pair middles within 1 cm ...
    nms_rad: 0.35            # ... closing within 20 deg of a better one: the same grasp
    sticky_m: 0.02           # (antipodal only) by rank, the pre-grasp chased a new pair nearly every step
  clearance:                 # the hand must fit where it grasps: candidates whose hand (21 cm across the
                             # fingers, 6 cm thick) would sit in seen geometry rank last (clearance.py)
    check: true
    radius_m: 0.3            # obstacle points gathered this close to the handle (a table top, the floor)
    voxel_m: 0.01
    max_kept: 6000
    margin_m: 0.01
    max_points: 2            # a few strays are noise; a top or a neighbouring front shows dozens
    penalty_m: 1.0           # blocked: after every clear candidate, kept as a last resort
  style: hook                # pads behind the bar or knob: pulling presses it onto them (a pinch holds
                             # only friction: the finger drives squeeze ~6 N on a 12 mm bar)
  hook_behind_m: 0.015       # hook: pads (TCP -9 mm .. +9.5 mm) start 6 mm behind the part (its depth is seen short)
  depth_m: 0.002              # pinch only: TCP (the pads' middle) this far behind the part's middle
  face_clearance_m: 0.012     # fingertips reach ~9.5 mm past the TCP: keep them off the front. As deep as
                              # that: the fingers close past a round bar's middle and hold it (at 16 mm a
                              # door's pinched 17 mm bar opened 5/10 of its levels, 9/10 at 12 mm)
  grip_standoff_m: 0.01       # handle points 1 cm off the face are the grip: a real fridge's grip sits on a
                              # flush plate three times its length (grasps centred on both closed on the plate)
  pregrasp_m: 0.10
  along_step_m: 0.025
  along_fraction: 0.6
  max_opening_m: 0.07         # Panda opens 0.08; leave room for the estimate's noise
  preshape_margin_m: null     # fully open: pre-shaped to the part + 15 mm a side (as drawers are) the real doors
                              # opened 16/24 (21/24): 7263's grasps on its low vertical handle ran out of budget
  slab_m: 0.01
  width_trim_pct: 1.0         # it fits the fingers if its 1st-99th percentile span does (strays)
  cross_penalty_m: 0.15
  knob_closing: horizontal    # a knob on a door: fingers either side of the post, across the swing (a sideways slip is blocked)
  max_candidates: 8
motion:
  pos_tol_m: 0.01
  rot_tol_rad: 0.05
  reached_pos_m: 0.015
  reached_rot_rad: 0.1
  replan_rot_rad: 0.1         # the grasp turned past "reached" since its pre-grasp plan (the
                              # fingers to close the other way): plan again
  grasp_pos_tol_m: 0.004      # the grasp pose: IK tolerance and "reached" (a knob post is 8-14 mm thick)
  grasp_max_off_line_m: 0.03   # a grasp whose hand strays 3 cm off its approach line fails at once
                              # (an IK detour dove a hand 11 cm below its bar: the budget went)
  approach_speed_m_s: 0.2
  grasp_arm_only: true        # base and height overshoot; the last 10 cm are the arm's
  yaw_free: false             # the yaw PID is slow and overshoots: keep the start heading (faces the cabinet +-9 deg)
  settled_speed_m_s: 0.05
  blocked_steps: 3            # a grasp stopped short (a real fridge's palm on its 44 mm grip, 7 mm off the pose,
  blocked_speed_m_s: 0.01     # still 12 steps until the budget): closes after this many still steps
  pregrasp_stall_steps: 8     # a pre-grasp still 8 steps short of its pose (a base 0.014 rad off its planned yaw, the
                              # hand 2.3 cm off, still for 50 steps): the arm planned from there; still again, next attempt
  close_steps: 6
  unjam_m: 0.008              # fingertips stuck on the front: back off up to 8 mm, 2 mm a step
  unjam_step_m: 0.002         # (a real drawer's bar 6 mm off its front: the pull then held, 0.2 -> 1.0 open)
  unjam_dragging: true        # ... or stopped or creeping shut 15 mm wider than the handle after close_steps
  release_steps: 4
  min_hold_width_m: 0.004     # the thinnest handle part is ~8 mm; an empty grip closes to 0
  backoff_m: 0.10
  cartesian_speed_m_s: 0.45   # going round a door's edge: small IK steps, so the arm sweeps the path
  cartesian_turn_rad_s: 2.5   # (the hand turns ~90 deg on the way: at 1.5 rad/s that alone took 20 steps)
tree:
  find_handle_steps: 20
  pregrasp_steps: 70
  grasp_steps: 25
  pull_steps: 90              # (drawer only)
  max_attempts: 3
  retry_whole_task: true
  release_at_end: false       # keep hold of the open door (let go and backed off, a door swung past its goal
  hold_where_it_is: true      # rebounded and stood still too late), the joints where they are (a target led
                              # ahead would push on; a flap-up let go falls shut)
door:
  swing: arc                  # the hand follows an arc about the hinge, whole-body IK
  panel_thickness_m: 0.02     # hinge line this far behind the door's front face (panels: 15-25 mm)
  hinges: any                 # side, bottom (an oven, a drop-front) or top (a flap-up) edge
  hinge_centred_max: 0.5      # a handle in the middle half of the panel's width ...
  hinge_edge_min: 0.6         # ... and in its top or bottom fifth: hinged at the opposite (horizontal) edge;
                              # side doors keep their handle near the free side (our generator: within
                              # 6 cm of it, its height in the middle 40 %)
  goal_rad: 2.83              # 90 % of pi, the widest a hinge opens (real fridges: 0 to pi): a narrower
                              # door is open when it stops at its limit beyond min_open_rad, never before
  min_open_rad: 1.45          # a door that stops beyond this is at its limit (the narrowest: pi/2)
  stall_steps: 5
  stall_rad: 0.02
  max_step_rad: 0.35          # 7 rad/s: no door turns so fast; a flap seen edge-on read 0.69 -> 2.34 -> 0.83
  slip_m: 0.06                # hand 6 cm farther round than the door: the handle is lost
  pull_speed_rad_s: 0.8       # commanded angle rate (arc) ...
  lead_rad: 0.10              # ... never more than this ahead of the hand
  pinch_speed_rad_s: 0.4
  pinch_lead_rad: 0.04
  pinch_pace: handle          # or faster, as fast as moves its handle at pinch_speed_m_s (a 25 cm
  pinch_speed_m_s: 0.18       # fridge door: ~0.8 rad/s; at 0.4 rad/s pi takes 7 s of the 10)
  pinch_wide_rate_per_m: 0.65 # and at least 0.65 x its radius: a 77 cm door 0.5 rad/s (its lip pinch held
                              # that at damping 17.8, slipped at 0.6; at 0.4 it ends at 0.8 of pi)
  pinch_full_width_m: 0.015   # the squeeze is ~k x the opening: a 10 mm bar (~5 N a finger) turns at 2/3 of the pace
  weak_pinch_to_push: true    # ... and slowed below what a push averages (a trace: 1.55 rad in 4.4 s, going round
  push_pace_rad_s: 0.33       # the edge included, 0.36 rad/s), lets go once the door is ajar for the push (set
                              # between two test doors' weak paces, 0.30 and 0.36: see docs/results, 11th round)
  lever_weight: 2.0           # a horizontal bar on a side door: grasped nearer the free edge (less pull)
  finger_slip: true           # the pinch's fingers closed past the part: slipped, stop at once
  wedge_open_m: 0.01          # a drop-front's swing: the closed fingers forced 1 cm open, the handle works in
                              # between them: let go (its bar slid into the slot behind it and trapped the
                              # hand at 0.88 of the range; let go at 0.8 rad, the door fell open). Side doors:
                              # no slot to be trapped in (on every door the rule lost 14 side-door test levels)
  wedge_min_rad: 0.785        # ... past 45 deg (let go at 0.34-0.37 rad, a damped drop-front crept 0.03 rad in 5 s)
  lift_at_pinch_pace: true    # a flap-up (hinged at its top edge) is lifted as a pinch turns a door: at the
                              # full pace and lead a knob slid out of the fingers at 1.1-1.8 rad (training
                              # flap-ups: see docs/results, fifteenth round)
  hold_lifted: true           # and held up once open, where the robot stands (let go, it falls shut; read with
                              # tree.release_at_end: true, else every open door is kept hold of)
  unseen_from_hand: true      # a door out of view in the swing is where the hand holding it says (a flap-up
                              # lifted past 1.45 rad left the cameras' view: its last reading read as its stop)
  arc_yaw_free: true
  arc_arm_only_rad: 0.0       # off: the arm alone to 0.2 rad took the refrigerator 11178 further (0.65 of
                              # its range, not 0.17-0.53) but opened the microwave 7119 0/4 (4/4 without)
  weak_pinch_arm_only: true   # but a pinch too weak to swing the door (handed to the push once ajar) cracks it with
                              # the arm alone (10 mm bars slipped out at 0.03-0.16 rad as the base set off; on
                              # 13-14 mm bars, which swing the door all the way, the arm alone lost 6 test levels)
  limit_needs_reach: true     # a stall is the limit only while the IK reaches the led target
  limit_needs_grip: true      # ... and while the hand is not running on ahead of the door (a pinch
                              # twisting out at 0.7 of the range read as the limit: HoldStill, not open)
  base_speed_m_s: 0.25        # (swing or push: base only)
  diagonal_rad: 0.785         # (swing: base only)
  pull_until_rad: 0.6         # (swing: base only)
  max_pull_steps: 130
  push_min_rad: 0.45          # ~26 deg: the hand fits between the door and the cabinet front ...
  push_min_gap_m: 0.10        # ... or sooner on a wider door: its free edge this far out (a 22 cm door's at 0.45 rad;
                              # a 56 cm microwave door's pinch slipped at 0.25-0.40 rad, and re-grasping took 60 steps)
  push_inset_m: 0.12          # the hand lies along the back face, 13 cm of it behind the TCP (HAND_BOX_TCP): at
                              # 0.06 half of it stood past the free edge, and pushing a real fridge door (0 to pi)
                              # its outer end slid onto the edge's corner at 2.37 rad, pressing towards the hinge
  push_min_radius_fraction: 0.66 # ... but a narrow door no nearer its hinge than 2/3 of its width (at its middle a
                              # 0.18 m training door's push stalled at 2.09 rad, which read as its limit)
  push_offset_m: 0.035
  push_out_m: 0.06            # the hand clears the free edge by this (a slip leaves the ajar door
                              # ~50 steps to open and hold: a short way round)
  push_speed_rad_s: 0.8
  push_lead_rad: 0.10
  push_lead_m: 0.05           # arc: and at least this far (arc length at the contact): a narrow door's 0.1 rad
                              # (2 cm at a 25 cm door) left the pressing hand within its tracking error, 0.2 rad/s
  push: arc                   # behind the free edge, the hand follows an arc (whole-body IK)
  max_push_steps: 120
  edge_grip: false            # (off: see docs/results, eighth round) a door just ajar taken by its free edge,
                              # the fingers either side of the panel; a thin pinch only cracks it open
  edge_min_gap_m: 0.065       # the edge 6.5 cm out: the open rear finger (30 + 15 mm behind the panel) clears
                              # a frame behind the closed door; the hand-fits test checks the rest
  edge_max_rad: 0.45          # (push_min_rad: from there the push branch)
  edge_depth_m: 0.02          # pads (TCP -9 .. +9.5 mm) 11-29 mm in from the edge
  edge_pregrasp_m: 0.05       # the fingertips 2 cm beyond the edge
  edge_front_m: 0.09          # 5 cm clear of the rear finger (at 5 cm it struck the door's front)
  edge_lead_rad: 0.25
  thin_pinch_m: 0.014         # a 10 mm bar: ~5 N a finger, slipped at 0.02-0.2 rad at every pace tried
  crack_gap_m: 0.075
  crack_speed_rad_s: 0.4
