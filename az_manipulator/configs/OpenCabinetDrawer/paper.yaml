# OpenCabinetDrawer, the seed paper's tree: pre-grasp -> grasp -> close -> pull by driving the
# base backwards while checking "open". Grasps ranked by distance to the handle centroid; a
# failed attempt takes the next one. Everything not below is as in default.yaml.
base: default
variant: paper
handle:
  cluster_cell_m: null        # the seed took the handle mask as one handle
look:
  search: hold                # the seed waits where it stands
grasp:
  sampler: axis_aligned     # the seed's grasps (centres along the handle, closing across it)
  clearance:
    check: false             # the seed never tests whether the hand fits
  width_trim_pct: 0.0         # the full span of the points
  grip_standoff_m: null       # the seed centred its grasps on the whole handle mask
  preshape_margin_m: null     # the seed reached every grasp with the fingers fully open
  style: pinch                # the seed: an antipodal grasp, pads on the handle's middle
motion:
  grasp_arm_only: false       # the seed: whole-body IK throughout
  replan_rot_rad: 0.0         # (the pre-grasp plan: arm-only grasps only)
  yaw_free: true              # ... yaw included
  unjam_m: 0.0                # the seed closed where it stood
  unjam_dragging: false
tree:
  release_at_end: false       # keep holding once open
  hold_where_it_is: false     # ... where the joints were last sent
drawer:
  pull: base                  # the seed: drive the base back, arm frozen
  pinch_pull: false           # the seed pulled every grasp alike
  slip_check: false           # the seed pulled on without checking the grasp
