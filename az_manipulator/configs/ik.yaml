# Drake inverse kinematics for the mobile panda (az_manipulator/planning/ik.py).
solver: auto                 # snopt | ipopt | auto (SNOPT when available: faster on small programs)
default_pos_tol_m: 0.01      # TCP position tolerance when a target names none
default_rot_tol_rad: 0.05    # TCP orientation tolerance when a target names none
# The solver gets the tolerances shrunk by this factor, so that its own feasibility slack
# can never push a returned solution past the tolerance we re-check with FK.
solver_tol_margin: 0.9
yaw_window_rad: 3.141592653589793  # the continuous base yaw may move this far from its current value
body_distance:
  link: body_link             # torso link of the Sciurus17 body
  offset_m: [0.0, 0.0, 0.15]  # chest point, between the two shoulders
  min_distance_m: 0.35        # each TCP stays at least this far from it: the arm must not fold into the body
# Weights of the quadratic cost that keeps the solution near the current joints: driving the
# base or the height actuator is slower and disturbs more than moving an arm joint.
cost_weights:
  base_xy: 10.0
  base_yaw: 10.0
  height: 5.0
  arm: 1.0
# A pull towards the exact target pose (the tolerances above are hard bounds only).
target_cost:
  position_per_m2: 300.0
  rotation: 1000.0        # times (1 - cos angle); stiffer pulls cost solve time
# SNOPT may return a feasible start unchanged although the pull to the target is far from met;
# such an answer (still this fraction of the tolerance off) is solved again with tighter bounds.
stuck_retry:
  min_error_fraction: 0.25
  tol_scale: 0.25
snopt:
  major_iterations_limit: 200
  major_feasibility_tolerance: 1.0e-6
  major_optimality_tolerance: 1.0e-3
# Fallback only (builds without SNOPT): about 20 ms a solve. Its last iterate is re-checked like any
# other, and a short iteration cap measured better than a long one (30 targets: 100 % vs 93 %).
ipopt:
  max_iter: 50
  tol: 1.0e-4
