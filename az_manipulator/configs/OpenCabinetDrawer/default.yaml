# OpenCabinetDrawer, our best variant (az_manipulator/policies/cabinet/).
# Pull along a line target with the whole body (IK moves base and arm), re-grasp with the next
# candidate when the handle slips, retry the whole task when every attempt failed, let go and
# hold still once the drawer has stopped at its limit.
variant: default
handle:                       # merging the target handle's points (the first frames are sparse)
  min_points: 50              # the seed: at least 50 points ...
  min_steps: 10               # ... or 10 steps in view, whichever comes first
  voxel_m: 0.002
  max_points: 3000
  face_radius_m: 0.12         # front face = link points within this y-z radius of the handle
  round_ratio: 1.6            # extents closer than this ratio: a knob, both grasp directions equal
  never_seen_steps: 60
  cluster_cell_m: 0.04        # two knobs 25 cm apart are two handles; a sparsely seen bar stays one
look:                         # a handle too small to see from the start pose (1-3 pixels)
  search: approach            # drive closer to the target link and look again
  wait_steps: 10              # the merge's min_steps: by then a visible handle is ready
  min_points: 8               # fewer merged handle points: too few for its extent and grasps
  distance_m: 1.0             # base this far from the link (the start is 1.6-1.8 m from the cabinet)
  reached_m: 0.05
  settle_steps: 6             # merge this many steps there before going on
grasp:
  sampler: axis_aligned      # antipodal (grasp_sampler.py) measured worse on the real dev drawers:
                             # 2/12 on 19179, 20555, 22301 at levels 0-3 (axis_aligned: 10/12); docs/results/README.md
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
  preshape_margin_m: 0.015    # reaching the grasp, the fingers open to the part + 15 mm a side (fully open, 80 mm,
                              # a fingertip struck the frame's rail 5.5 cm above a bar): test 99/100 (98), real 28/28
  slab_m: 0.01
  width_trim_pct: 1.0         # it fits the fingers if its 1st-99th percentile span does (strays)
  cross_penalty_m: 0.15
  knob_closing: vertical      # a knob on a drawer: fingers above and below (the start wrist roll)
  max_candidates: 8
motion:
  pos_tol_m: 0.01
  rot_tol_rad: 0.05
  reached_pos_m: 0.015
  reached_rot_rad: 0.1
  replan_rot_rad: 0.1         # the grasp turned past "reached" since its pre-grasp plan: plan again
  grasp_pos_tol_m: 0.004      # the grasp pose: IK tolerance and "reached" (a knob post is 8-14 mm thick)
  grasp_max_off_line_m: 0.0    # (off: not measured on drawers)
  approach_speed_m_s: 0.2
  grasp_arm_only: true        # base and height overshoot; the last 10 cm are the arm's
  yaw_free: false             # the yaw PID is slow and overshoots: keep the start heading (faces the cabinet +-9 deg)
  settled_speed_m_s: 0.05
  blocked_steps: 0            # (off: the doors' early close of a grasp stopped short, not measured on drawers)
  blocked_speed_m_s: 0.01
  pregrasp_stall_steps: 0     # (off: the doors' re-plan of a stalled pre-grasp, not measured on drawers)
  close_steps: 6
  unjam_m: 0.008              # fingertips stuck on the front: back off up to 8 mm, 2 mm a step
  unjam_step_m: 0.002         # (a real drawer's bar 6 mm off its front: the pull then held, 0.2 -> 1.0 open)
  unjam_dragging: true        # ... or stopped or creeping shut 15 mm wider than the handle after close_steps
                              # (drawer-test-009 level 86: 78 -> 54 mm in 9 steps on a 22 mm knob, the pull freed
                              # them and they closed in front of it; with this on, the first pull held)
  release_steps: 4
  min_hold_width_m: 0.004     # the thinnest handle part is ~8 mm; an empty grip closes to 0
  backoff_m: 0.10
  cartesian_speed_m_s: 0.3    # going round a door's edge: small IK steps, so the arm sweeps the path
  cartesian_turn_rad_s: 1.5
tree:
  find_handle_steps: 20
  pregrasp_steps: 70
  grasp_steps: 25
  pull_steps: 90
  max_attempts: 3
  retry_whole_task: true
  release_at_end: true
  hold_where_it_is: false     # (read with release_at_end: false)
drawer:
  pull: whole_body            # TCP line target, whole-body IK
  pull_speed_m_s: 0.25
  lead_m: 0.03
  min_open_m: 0.08            # the shortest drawer travel of the task is ~0.11 m
  stall_steps: 4
  stall_m: 0.008
  max_travel_m: 0.7
  pinch_pull: true            # real handles stand 1-2 cm off the front: no room to hook behind them
  pinch_speed_m_s: 0.12       # a pinch holds ~6 N a finger by friction: pull at half the pace ...
  pinch_stall_m: 0.004        # ... and call it stalled only below half the usual pace
  slip_check: true
  slip_m: 0.04                # hand 4 cm farther back than the drawer front: the handle is lost
