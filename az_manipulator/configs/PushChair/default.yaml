# PushChair policy, our best variant (az_manipulator/policies/chair/).
# Hug the chair from behind (both hands beside it, low; its back against the body column),
# carry it to the target while re-estimating it from the seat seen from above, turn so it goes
# ahead of the base, let go and back off so it comes to rest, re-check and nudge if needed.
variant: default
perception:
  min_z_m: 0.03                # object points: above the floor ...
  max_z_m: 1.6                 # ... below the top of any chair
  max_range_m: 2.5             # ... and within this of the base on each axis
  cluster_cell_m: 0.05         # connected-component grid isolating the chair
  min_points: 60
  seat_band_m: [0.35, 0.62]    # seat tops of office chairs: 0.45-0.55 m
  seat_bin_m: 0.01
  seat_half_thickness_m: 0.015
  seat_min_points: 30
  seat_box_m: [0.2, 1.3, 0.6]  # robot frame: x from, x to, |y| up to (the space between the arms)
  seat_width_range_m: [0.3, 0.75]
  seat_min_depth_m: 0.15        # seen over the backrest, a seat shows 0.3-0.5 m of its depth
  view_cut_margin_m: 0.03
  min_edge_length_m: 0.3
  front_edge_depth_m: 0.04
  front_to_root_m: 0.26        # seat front edge to the column axis (measured on training chairs)
  seat_max_ahead_m: 0.9        # farther, the seat is only glimpsed over the backrest
  tilt_min_spread_m: 0.2
  extent_percentile: 2.0
belief:
  sources: [frame, seat]
  smoothing: 0.5
  gate_m: 0.15
  reset_after_misses: 8
  seat_frame_agree_m: 0.2      # the PCA centre is off by up to ~0.13 along the chair's axis
go_behind:
  when: target_off_line        # circle to the chair's far side when the target lies off the line
  max_angle_rad: 0.6
  done_angle_rad: 0.3
  min_distance_m: 0.3
  radius_min_m: 0.95           # start-pose hands reach 0.76 m ahead, 0.8 m to the side: clear of the chair
  speed_m_s: 0.5               # the base's top speed: going round costs time
  step_rad: 0.3
hug:
  hand_forward_m: 0.6
  hand_lateral_m: [0.42, 0.48, 0.54]  # chairs are up to ~0.68 m wide at seat height (armrest posts)
  hand_height_m: 0.45
  body_height_m: 0.5           # column top at 0.5 m: it meets the chair low on its back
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
  engaged_rear_m: 0.2          # the column's front face is 0.15 m ahead of the base centre
  engaged_centre_m: 0.57
  contact_steps: 5
  contact_advance_m: 0.04
  contact_still_m: 0.015
  contact_max_rear_m: 0.4
  lost_m: 0.95
  lost_sideways_m: 0.4          # the hands are 0.42-0.54 m out
  lost_unseen_steps: 8
carry:
  speed_m_s: 0.3
  slow_gain_per_s: 1.3
  min_speed_m_s: 0.02
  method: turn_and_watch       # turn the chair ahead, slow sideways, keep contact, watch tilt and loss
  turn_rate_rad_s: 0.3
  turn_min_dist_m: 0.2
  min_speed_share: 0.3
  keep_contact_gain: 1.0
  stop_m: 0.035
  max_tilt_rad: 0.1            # the task fails at 0.157 (0.05 pi)
  tilt_steps: 3                # one odd seat fit is not a tilt
settle:
  finish: let_go               # let go and back off once there, so the chair is left static
  back_off_m: 0.25
  back_off_speed_m_s: 0.2
  back_off_slow_gain_per_s: 3.0
  backed_off_m: 0.02
  still_m: 0.004
  still_steps: 4
  tolerance_m: 0.07
  max_nudges: 2
budgets:
  see_steps: 10
  go_behind_steps: 80
  hug_steps: 60
  engage_steps: 60
  carry_steps: 160
  settle_steps: 40
control:
  yaw_kp: 3.0                  # the paper's 0.5 turns too slowly for a 10 s episode
  yaw_ki: 0.0
