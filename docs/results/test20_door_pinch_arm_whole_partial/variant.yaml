# The --config of this run. pinch_arm_only_rad and pinch_pos_tol_m existed only in the session's
# working code (test20_door/code.patch plus those two keys: a pinched swing moved the arm alone
# to that door angle, its IK position tolerance that); neither landed, so this file no longer loads.
base: default
door:
  pinch_arm_only_rad: 3.2
  pinch_pos_tol_m: 0.003
