# What a policy accepts as a real robot state (az_manipulator/policies/input_checks.py). An agent
# vector with a value outside these (or NaN / inf) is a broken frame: the policy holds still and
# says why in failure_reason, and goes on when good frames return. The scene is a few metres
# across and the fastest joint moves at 3.14 rad/s, so these are far beyond any real state and
# only a simulator blow-up reaches them.
max_abs_position_m: 100.0     # fingertip positions and base x, y (world frame)
max_abs_yaw_rad: 1000.0       # base yaw: a continuous joint, may wind up over an episode
max_abs_joint: 100.0          # height (m), arm joints (rad), fingers (m)
max_abs_velocity: 100.0       # every velocity entry (m/s or rad/s)
# Points of the cloud farther than this from the origin on any axis are dropped with NaN / inf
# ones before perception sees them (as perception.yaml's cloud.max_abs_coord_m).
max_abs_coord_m: 100.0
