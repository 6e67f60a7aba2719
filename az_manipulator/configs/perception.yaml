# Perception parameters (az_manipulator/perception/). Units in the names: _m metres, _deg degrees.
cloud:
  ground_z_m: 0.01             # points at or below this height are floor
  max_abs_coord_m: 100.0       # anything farther from the origin is a rendering artefact

handle:
  # The paper: merge handle points over steps until at least 50 points or 10 steps,
  # whichever comes first, before the centroid is trusted (early frames are sparse).
  ready_min_points: 50
  ready_min_steps: 10
  min_points: 5                # fewer points than this: "not seen"
  voxel_m: 0.003               # merged points are voxelised so re-seen surfaces do not weigh more
  max_points: 5000             # oldest points are dropped beyond this many merged points
  extent_percentile: 2.0       # extents are robust ranges between this and 100 minus it
  knob_max_length_m: 0.045     # in-plane long extent below this: a knob
  bar_min_elongation: 1.8      # long / short in-plane extent at least this: a bar
  vertical_min_cos: 0.7071     # |axis . z| at least this: a vertical bar (45 deg)
  front_fit_radius_m: 0.25     # target-link points this close to the handle fit the front plane
  front_inlier_m: 0.004        # RANSAC inlier distance of that plane
  front_iterations: 150

grasp:
  gripper_max_opening_m: 0.08  # Panda
  width_margin_m: 0.01         # a pair must be this much narrower than the opening
  min_width_m: 0.004
  friction_cone_deg: 25.0      # each contact normal within this of the closing line
  axis_snap_deg: 25.0          # closing axis within this of vertical or horizontal, else rejected
  normal_radius_m: 0.012       # open3d normal estimation: hybrid radius / neighbour search
  normal_max_nn: 16
  mirror_completion: true      # add the unseen back of the handle by its symmetry about its axis
  max_seed_points: 400         # contacts tried as the first finger (random subset)
  finger_depth_m: 0.012        # fingertips reach this far past the grasp point along the approach
  min_clearance_m: 0.004       # fingertips closer than this to the door/drawer surface: rejected
  clearance_ref_m: 0.02        # clearance at which the clearance term saturates
  centroid_scale_m: 0.03       # distance to the handle centroid where its term falls to 1/e
  centroid_weight: 0.7
  clearance_weight: 0.3
  dedup_m: 0.005               # grasps closer than this (same closing axis) are one
  max_grasps: 20
  seed: 0

opening:
  min_points: 30               # target-link points needed to measure anything
  slab_m: 0.006                # drawer: thickness of the slab holding the front face
  slab_min_fraction: 0.15      # ... that slab must hold this share of the points
  ransac_iterations: 300
  ransac_inlier_m: 0.004
  plane_max_tilt_deg: 20.0     # door: plane normal within this of horizontal
  door_thickness_m: 0.02       # hinge axis lies this far behind the door's front face
  min_angle_for_hinge_deg: 4.0 # below this the two planes are too close to intersect
  seed: 0

rim:
  min_points: 40               # object points needed
  slice_m: 0.01                # z-slice height
  slice_min_points: 25         # the rim is the highest slice holding at least this many points
  slice_min_fraction_of_peak: 0.4  # ... and this share of the fullest slice's count
  top_band_m: 0.004            # points this close below the rim top describe its top face
  thickness_percentiles: [10.0, 90.0]  # radial spread of the top face = thickness
  thin_rim_max_m: 0.05         # thinner rims are grasped (fingers open 8 cm), thicker ones hugged
  min_radius_m: 0.05
  max_radius_m: 0.6
  object_min_z_m: 0.12         # bucket points: above the target platform's top (z = 0.1 m)
  cluster_cell_m: 0.04         # grid cell of the connected-component step that isolates the bucket

chair:
  min_points: 60
  backrest_min_height_fraction: 0.7  # points above this share of the chair's height: backrest
  backrest_min_points: 20
  extent_percentile: 1.0       # bounding box between these percentiles (outliers)
  cluster_cell_m: 0.05         # grid cell of the connected-component step
  min_height_m: 0.03           # points below this are floor
  # Office chairs stand on a five-star base about 0.7 m across (PushChair's chairs at scale 0.8:
  # 0.69-0.75 m front to back). A box shallower than this is a chair seen from behind.
  footprint_depth_m: 0.72
  min_seat_offset_m: 0.03      # mean of all points this far ahead of the backrest's: the seat side
