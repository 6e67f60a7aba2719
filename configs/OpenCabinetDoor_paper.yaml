# OpenCabinetDoor, the seed paper's tree (az_manipulator/policies/open_cabinet.py):
# pre-grasp -> grasp -> close -> drive the base diagonally back and away from the hinge side while
# checking "open" -> once ajar, let go, go round the free edge and pry the door with the base.
variant: paper
handle:                       # merging the target handle's points (the first frames are sparse)
  min_points: 50              # the seed: at least 50 points ...
  min_steps: 10               # ... or 10 steps in view, whichever comes first
  voxel_m: 0.002
  max_points: 3000
  face_radius_m: 0.12         # front face = link points within this y-z radius of the handle
  round_ratio: 1.6            # extents closer than this ratio: a knob, both grasp directions equal
  never_seen_steps: 60
grasp:
  style: pinch               # the seed: an antipodal grasp, pads on the handle's middle
  hook_behind_m: 0.015       # hook: pads (TCP -9 mm .. +9.5 mm) start 6 mm behind the part (its depth is seen short)
  depth_m: 0.002              # pinch only: TCP (the pads' middle) this far behind the part's middle
  face_clearance_m: 0.012     # fingertips reach ~9.5 mm past the TCP: keep them off the front
  pregrasp_m: 0.10
  along_step_m: 0.025
  along_fraction: 0.6
  max_opening_m: 0.07         # Panda opens 0.08; leave room for the estimate's noise
  slab_m: 0.01
  cross_penalty_m: 0.15
  knob_closing: vertical      # the seed had no preference: the start wrist roll
  max_candidates: 8
motion:
  pos_tol_m: 0.01
  rot_tol_rad: 0.05
  reached_pos_m: 0.015
  reached_rot_rad: 0.1
  grasp_pos_tol_m: 0.004      # the grasp pose: IK tolerance and "reached" (a knob post is 8-14 mm thick)
  approach_speed_m_s: 0.2
  grasp_arm_only: false       # the seed: whole-body IK throughout
  yaw_free: true              # the seed: whole-body IK, yaw included
  settled_speed_m_s: 0.05
  close_steps: 6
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
  release_at_end: false
door:
  mode: base                  # the seed: the base drives, the arm is frozen
  panel_thickness_m: 0.02
  goal_rad: 1.95
  min_open_rad: 1.45
  stall_steps: 5
  stall_rad: 0.02
  slip_m: 0.06
  pull_speed_rad_s: 0.8       # (arc mode only)
  lead_rad: 0.10              # (arc mode only)
  pinch_speed_rad_s: 0.4       # (arc mode only)
  pinch_lead_rad: 0.04         # (arc mode only)
  arc_yaw_free: true          # (arc mode only)
  base_speed_m_s: 0.25        # diagonal drive speed
  diagonal_rad: 0.785         # 45 deg off straight back, away from the hinge side
  pull_until_rad: 0.6         # ajar enough to pry: let go
  max_pull_steps: 80
  push_min_rad: 0.45
  push_inset_m: 0.06
  push_offset_m: 0.035
  push_out_m: 0.10
  push_speed_rad_s: 0.8       # (arc push only)
  push_lead_rad: 0.10
  push_with_base: true        # the seed: pry with the base, arm frozen
  max_push_steps: 120
