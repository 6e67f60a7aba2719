# PushChair as the seed paper describes it: base in front of the chair (behind its backrest), hug
# it with both arms, drive the base so the chair centre (PCA of the backrest, bounding-box middle)
# reaches the target, then nudge: keep re-estimating the centre and correcting while still
# hugging. The paper's PID gains. Phases end on observed conditions (the 2021 code ran them on
# step counters). Everything not below is as in default.yaml.
base: default
variant: paper
belief:
  sources: [frame]            # the paper's chair centre only
  smoothing: 1.0              # no smoothing, no gate: each frame's estimate as it is
  gate_m: 10.0
  reset_after_misses: 1
go_behind:
  when: never                 # the paper hugs from where it stands
carry:
  slow_gain_per_s: 1.0
  method: keep_heading        # the chair goes where the base goes; no tilt or loss watch
settle:
  finish: keep_hugging        # nudge while hugging; never let go
  back_off_m: 0.0
  max_nudges: 3
control:
  yaw_kp: null                # the paper's gains (configs/control_default.yaml)
  yaw_ki: null
