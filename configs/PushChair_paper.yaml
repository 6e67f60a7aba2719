# PushChair policy as the seed paper describes it (az_manipulator/policies/push_chair.py):
# base in front of the chair (behind its backrest), hug it with both arms, drive the base so
# the chair centre (PCA of the backrest, bounding-box middle) reaches the target, then nudge:
# keep re-estimating the centre and correcting while still hugging. The paper's PID gains.
# Phases end on observed conditions (the 2021 code ran them on step counters).
variant: paper
perception:
  min_z_m: 0.03
  max_z_m: 1.6
  max_range_m: 2.5
  cluster_cell_m: 0.05
  min_points: 60
  seat_band_m: [0.35, 0.62]
  seat_bin_m: 0.01
  seat_half_thickness_m: 0.015
  seat_min_points: 30
  seat_box_m: [0.2, 1.3, 0.6]
  seat_width_range_m: [0.3, 0.75]
  seat_min_depth_m: 0.15        # seen over the backrest, a seat shows 0.3-0.5 m of its depth
  view_cut_margin_m: 0.03
  min_edge_length_m: 0.3
  front_edge_depth_m: 0.04
  front_to_root_m: 0.26
  seat_max_ahead_m: 0.9
  tilt_min_spread_m: 0.2
  extent_percentile: 2.0
belief:
  sources: [frame]             # the paper's chair centre only
  smoothing: 1.0
  gate_m: 10.0
  reset_after_misses: 1
  seat_frame_agree_m: 0.2
go_behind:
  enabled: false                # the paper hugs from where it stands
  max_angle_rad: 0.6
  done_angle_rad: 0.3
  min_distance_m: 0.3
  radius_min_m: 0.95           # start-pose hands reach 0.76 m ahead, 0.8 m to the side: clear of the chair
  speed_m_s: 0.4
  step_rad: 0.25
hug:
  hand_forward_m: 0.6
  hand_lateral_m: [0.42, 0.48, 0.54]  # chairs are up to ~0.68 m wide at seat height (armrest posts)
  hand_height_m: 0.45
  body_height_m: 0.5
  approach: [1.0, 0.0, 0.0]
  closing: [0.0, 0.0, 1.0]
  pos_tol_m: 0.01
  rot_tol_rad: 0.1
  reached_rad: 0.15
  height_tol_m: 0.03
approach:
  sweep_x_m: [0.35, 0.85]     # the hands swing in 0.5-0.8 m ahead, from 0.8 m to each side
  sweep_margin_m: 0.06
  sweep_z_max_m: 1.4
  sweep_clearance_m: 0.6
  back_off_speed_m_s: 0.3
  face_tol_rad: 0.1
  free_turn_rate_rad_s: 1.5
  engage_speed_m_s: 0.3
  engage_slow_gain_per_s: 2.0
  engage_min_speed_m_s: 0.05
  engaged_rear_m: 0.2
  engaged_centre_m: 0.57
  contact_steps: 5
  contact_advance_m: 0.04
  contact_still_m: 0.015
  contact_max_rear_m: 0.4
  lost_m: 10.0                 # no "lost the chair" check
  lost_sideways_m: 10.0
  lost_unseen_steps: 1000000
carry:
  speed_m_s: 0.3
  slow_gain_per_s: 1.0
  min_speed_m_s: 0.02
  turn_to_target: false        # the base keeps its heading; the chair goes where the base goes
  turn_rate_rad_s: 0.4
  turn_min_dist_m: 0.2
  sideways_slowdown: false
  min_speed_share: 0.3
  keep_contact_gain: 0.0
  stop_m: 0.035
  max_tilt_rad: 10.0           # no tilt watch
  tilt_steps: 3
settle:
  release: false               # nudge while hugging; never let go
  back_off_m: 0.0
  back_off_speed_m_s: 0.2
  back_off_slow_gain_per_s: 3.0
  backed_off_m: 0.02
  still_m: 0.004
  still_steps: 4
  tolerance_m: 0.07
  max_nudges: 3
budgets:
  see_steps: 10
  go_behind_steps: 80
  hug_steps: 60
  engage_steps: 60
  carry_steps: 160
  settle_steps: 40
control:
  yaw_kp: null                 # the paper's gains (configs/control_default.yaml)
  yaw_ki: null
