"""The chair's centre and heading for PushChair.

The robot sees the chair mostly from behind, so the plain mean of its points lies too far
back (seed paper: 0.11 m error against 0.038 m for this method). Instead the backrest (the
chair's upper points) gives the chair's axes in the ground plane by PCA: its long axis is the
backrest's width, the perpendicular is front-back. The centre is the middle of the chair's
bounding box along both axes; the seat faces away from the backrest.

Seen from straight behind, the backrest hides the seat and the base, so the visible box is only
as deep as the backrest. The centre along the front axis is then taken as at least half a
typical chair footprint (``footprint_depth_m``) in front of the rearmost point: the box middle
when the chair shows more depth than that, the prior otherwise.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cloud import SegmentedCloud, as_points, largest_cluster, pca, robust_range
from .config import ChairConfig, default_config


@dataclass(frozen=True)
class ChairFrame:
    seen: bool
    centre_m: np.ndarray | None = None  # (3,) middle of the bounding box in the ground plane, z = 0
    heading_rad: float = float("nan")  # world yaw of the direction the seat faces
    backrest_axis: np.ndarray | None = None  # (3,) horizontal unit along the backrest's width
    front_axis: np.ndarray | None = None  # (3,) horizontal unit, backrest -> seat front
    extents_m: np.ndarray | None = None  # (2,) bounding box along backrest_axis and front_axis
    mean_m: np.ndarray | None = None  # (3,) plain mean of the chair's points (for comparison)
    n_points: int = 0
    n_backrest_points: int = 0


def chair_points(cloud: SegmentedCloud, cfg: ChairConfig | None = None) -> np.ndarray:
    """The chair from a PushChair cloud: not robot, above the floor, the largest connected
    group (the target marker at the origin is a separate one)."""
    cfg = cfg or default_config().chair
    p = cloud.without("robot").xyz
    p = p[p[:, 2] > cfg.min_height_m]
    if len(p) == 0:
        return p
    return p[largest_cluster(p, cfg.cluster_cell_m)]


def estimate_chair_frame(points, viewpoint_xy=None, cfg: ChairConfig | None = None) -> ChairFrame:
    """Centre and heading of a chair from its points (metres, world frame, floor removed).

    ``viewpoint_xy`` (the robot base, from ``obs["agent"]``) settles which way the chair faces
    when only the backrest is visible: then it is seen from behind.
    """
    cfg = cfg or default_config().chair
    p = as_points(points)
    if len(p) < cfg.min_points:
        return ChairFrame(False, n_points=len(p))
    z = p[:, 2]
    z_lo, z_hi = z.min(), z.max()
    back = p[z >= z_lo + cfg.backrest_min_height_fraction * (z_hi - z_lo)]
    if len(back) < cfg.backrest_min_points:
        return ChairFrame(False, n_points=len(p), n_backrest_points=len(back))
    _, w, vecs = pca(back[:, :2])
    if w[0] <= 1e-12:
        return ChairFrame(False, n_points=len(p), n_backrest_points=len(back))
    u = np.array([vecs[0, 0], vecs[1, 0], 0.0])
    v = np.array([-u[1], u[0], 0.0])
    ahead = float((p.mean(0) - back.mean(0)) @ v)  # the rest of the chair lies in front of the backrest
    if abs(ahead) >= cfg.min_seat_offset_m or viewpoint_xy is None:
        if ahead < 0:
            v = -v
    elif float((back.mean(0)[:2] - np.asarray(viewpoint_xy, float)[:2]) @ v[:2]) < 0:
        v = -v  # only the backrest shows: it is seen from behind, the seat faces away from the viewer
    if float(np.cross(u, v)[2]) < 0:  # keep (u, v, up) right-handed
        u = -u
    lo_u, hi_u = robust_range(p @ u, cfg.extent_percentile)
    lo_v, hi_v = robust_range(p @ v, cfg.extent_percentile)
    centre_v = max((lo_v + hi_v) / 2, lo_v + cfg.footprint_depth_m / 2)
    centre = u * (lo_u + hi_u) / 2 + v * centre_v
    return ChairFrame(True, centre, float(np.arctan2(v[1], v[0])), u, v, np.array([hi_u - lo_u, hi_v - lo_v]),
                      p.mean(0), len(p), len(back))
