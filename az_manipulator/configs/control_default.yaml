# Joint-space control: PID per joint group + first-order low-pass (az_manipulator/control/).
# Gains are the seed paper's (section "PID Controller"). kd > 0 made it jitter there.
dt_s: 0.05                  # one policy step: env.step holds an action for 5 ticks at 100 Hz
# What the PID output means. velocity: m/s or rad/s (divided by the action ranges afterwards);
# normalized_action: directly in action units [-1, 1]. The paper does not say which it used.
gains_act_on: velocity
pid:
  base_translation: {kp: 20.0, ki: 0.5, kd: 0.0}   # world-frame x, y error (m)
  height: {kp: 20.0, ki: 0.5, kd: 0.0}             # linear actuator error (m)
  arm: {kp: 10.0, ki: 2.0, kd: 0.0}                # each arm joint error (rad)
  base_rotation: {kp: 0.5, ki: 0.2, kd: 0.0}       # yaw error (rad), wrapped to [-pi, pi]
low_pass:
  enabled: true
  fs_hz: 100.0              # the paper's filter: sampling 100 Hz, cut-off 40 Hz
  fc_hz: 40.0
# The challenge's action box: each entry in [-1, 1] maps linearly onto these.
action_ranges:
  base_xy_m_s: 0.5          # base x, y velocity, in the robot's own frame
  base_yaw_rad_s: 3.14
  height_m_s: 0.5
  arm_rad_s: 3.14
  finger_m: 0.04            # finger joint range: action -1..1 maps onto 0..0.04 m (+1 open, -1 closed)
