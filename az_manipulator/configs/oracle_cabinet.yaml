# Privileged scripted oracle for OpenCabinetDrawer-v0 / OpenCabinetDoor-v0
# (az_manipulator/sim/oracles/cabinet.py). Simulation-side only: it reads the simulator state.
ik:
  pos_tol_m: 0.003           # TCP position tolerance of every IK solve
  rot_tol_rad: 0.03          # TCP orientation tolerance
grasp:
  pregrasp_distance_m: 0.10  # the straight insertion starts this far out along the approach axis
  finger_clearance_m: 0.02   # finger opening beyond the handle's half width while moving in
  hook_clearance_m: 0.004    # hook grasp: handle this far behind the finger pads
  tip_clearance_m: 0.002     # fingertips keep this far from the front face
  close_steps: 3             # the fingers close for at least this many steps ...
  max_close_steps: 8         # ... and until they stop moving, at most this many
  fingers_settled_m: 0.0003  # "stopped": the opening shrank less than this in one step
  hook_check_margin_m: 0.0035  # a hook's fingers close at least this much tighter than the handle
approach:
  arrive_pos_tol_m: 0.015    # pre-grasp reached when the TCP is this close ...
  arrive_rot_tol_rad: 0.08   # ... turned this close ...
  arrive_speed_m_s: 0.15     # ... and slower than this
  insert_step_m: 0.025       # straight insertion: one waypoint per step, this far apart
  settle_pos_tol_m: 0.002    # at the grasp pose: close the fingers once the TCP is this close
  max_settle_steps: 10
  max_approach_steps: 90     # re-plan the approach if the pre-grasp pose takes longer than this
pull:
  speed_m_s: 0.3             # the held point moves this fast (a door: along its arc) ...
  leash_m: 0.04              # ... led by a commanded joint value at most this far ahead of the TCP
  pinch_friction_budget: 0.9  # a pinch pulls with at most this times the fingers' squeeze force
  pinch_max_speed_m_s: 0.20  # and moves the held point no faster than this
  pinch_slide_per_step_m: 0.0005  # pads sliding faster than this along the plate: slow down (x0.8 a step)
  pinch_min_speed_factor: 0.4
  pinch_regrip_slide_m: 0.015  # pads crept this far along the plate: open, move back, close again
  ramp_steps: 4              # the pull speed ramps up over this many steps (inertia loads the grip)
  pinch_rotation_lead: 0.5   # a pinch turns only this share of the way to the commanded joint value
  goal_fraction: 0.97        # pull the joint towards lower + goal_fraction (upper - lower)
  done_fraction: 0.93        # then stop and hold still (success needs 0.9, static 10 steps)
  slip_distance_m: 0.03      # TCP this far from where the grasp should be: lost, regrasp
  max_ik_failures: 4         # consecutive failed IK steps before letting go and regrasping
  release_steps: 3           # opening the fingers before a regrasp
tracking:
  kp_base: 12.0              # 1/s: velocity = kp * joint error, then scaled as one vector
  kp_yaw: 12.0
  kp_height: 12.0
  kp_arm: 12.0
  ki_base: 20.0              # 1/s^2: integral of the joint error, for drives that give way under load
  ki_yaw: 20.0
  ki_height: 20.0
  ki_arm: 20.0
  integral_share: 0.05       # the integral term is capped at this share of each velocity limit
  speed_fraction: 1.0        # of the action ranges (base 0.5 m/s, arm 3.14 rad/s ...)
