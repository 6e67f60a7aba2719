# Perception parameters (az_manipulator/perception/). Units in the names: _m metres, _deg degrees.
# The cabinet handle, its grasps and the opening are the cabinet policies' (configs/OpenCabinet*/).
cloud:
  ground_z_m: 0.01             # points at or below this height are floor
  max_abs_coord_m: 100.0       # anything farther from the origin is a rendering artefact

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

chair:
  min_points: 60
  backrest_min_height_fraction: 0.7  # points above this share of the chair's height: backrest
  backrest_min_points: 20
  extent_percentile: 1.0       # bounding box between these percentiles (outliers)
  # Office chairs stand on a five-star base about 0.7 m across (PushChair's chairs at scale 0.8:
  # 0.69-0.75 m front to back). A box shallower than this is a chair seen from behind.
  footprint_depth_m: 0.72
  min_seat_offset_m: 0.03      # mean of all points this far ahead of the backrest's: the seat side
