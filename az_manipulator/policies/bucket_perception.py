"""What the MoveBucket policy sees of the bucket, per step: the rim, the lip's underside, and
where the handle lies across the rim.

The rim (:func:`az_manipulator.perception.bucket.estimate_rim`: the highest well-filled z-slice,
a circle fit, the top face's radial spread as thickness) gives the centre, the rim's height and
its inner and outer radius. Two more features serve the hands:

- ``lip_bottom_m``: the lowest point of the rim's outer face. A hug goes just under it, so a
  slipping bucket still hangs on the hands by its lip; a thick lip hides the wall below it from
  the cameras (they look down at 45 degrees), so the outer face is what can be measured.
- ``handle_clutter``: per direction round the rim, how many points stand where the fingers of a
  rim grasp would go but are not rim (the handle's wire lies across the rim on one side). A rim
  grasp picks the opposite pair of directions with the least clutter.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from az_manipulator.perception.bucket import RimEstimate, estimate_rim
from az_manipulator.perception.config import RimConfig, default_config


@dataclass(frozen=True)
class BucketPerceptionParams:
    min_z_m: float  # bucket points: above the target platform's top (z = 0.1 m) and this margin
    max_z_m: float
    max_range_m: float  # ... and within this of the base on each axis
    cluster_cell_m: float  # connected-component grid that isolates the bucket
    min_points: int
    outer_face_band_m: float  # points within this outside-or-inside of the rim's outer radius: its outer face
    lip_max_depth_m: float  # the lip's underside is searched at most this far below the rim
    clutter_sectors: int  # directions round the rim for the handle clutter
    clutter_radial_m: float  # finger region: this far inside and outside the rim ...
    clutter_below_m: float  # ... from this far below the rim top ...
    clutter_above_m: float  # ... to this far above it
    rim_face_tol_m: float  # points this close to the rim's top face (or on the wall below it) are rim


@dataclass(frozen=True)
class BucketView:
    """One step's bucket estimate (world frame, metres)."""
    seen: bool
    centre_xy: np.ndarray | None = None
    rim_z: float = float("nan")  # rim top height
    inner_radius_m: float = float("nan")
    outer_radius_m: float = float("nan")
    thickness_m: float = float("nan")
    graspable: bool = False  # the perception module's thin-rim verdict
    lip_bottom_m: float = float("nan")
    sector_angles: np.ndarray | None = None  # world yaw of each clutter sector's middle
    handle_clutter: np.ndarray | None = None  # points per sector
    n_points: int = 0


def bucket_view(points: np.ndarray, p: BucketPerceptionParams, rim_cfg: RimConfig | None = None) -> BucketView:
    rim: RimEstimate = estimate_rim(points, rim_cfg or default_config().rim)
    if not rim.seen:
        return BucketView(False, n_points=len(points))
    c = rim.centre_m[:2]
    inner, outer = rim.radius_m - rim.thickness_m / 2, rim.radius_m + rim.thickness_m / 2
    rel = points[:, :2] - c
    r = np.linalg.norm(rel, axis=1)
    dz = points[:, 2] - rim.height_m
    angles, clutter = _handle_clutter(rel, r, dz, inner, outer, p)
    return BucketView(True, c.copy(), rim.height_m, inner, outer, rim.thickness_m, rim.graspable,
                      _lip_bottom(r, dz, outer, rim.height_m, p), angles, clutter, len(points))


def _lip_bottom(r: np.ndarray, dz: np.ndarray, outer: float, rim_z: float, p: BucketPerceptionParams) -> float:
    face = (np.abs(r - outer) <= p.outer_face_band_m) & (dz <= 0) & (dz >= -p.lip_max_depth_m)
    if np.count_nonzero(face) < 5:
        return float("nan")
    return float(rim_z + np.percentile(dz[face], 2))


def _handle_clutter(rel, r, dz, inner, outer, p: BucketPerceptionParams) -> tuple[np.ndarray, np.ndarray]:
    n = p.clutter_sectors
    angles = (np.arange(n) + 0.5) * 2 * np.pi / n - np.pi
    region = (r > inner - p.clutter_radial_m) & (r < outer + p.clutter_radial_m) & \
             (dz > -p.clutter_below_m) & (dz < p.clutter_above_m)
    on_rim = (r > inner - p.rim_face_tol_m) & (r < outer + p.rim_face_tol_m) & (dz < p.rim_face_tol_m)
    odd = region & ~on_rim
    sector = ((np.arctan2(rel[odd, 1], rel[odd, 0]) + np.pi) / (2 * np.pi) * n).astype(int) % n
    return angles, np.bincount(sector, minlength=n).astype(float)
