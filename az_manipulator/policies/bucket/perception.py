"""What the MoveBucket policy sees of the bucket, per step: the rim, the lip's underside, and
where the handle lies across the rim.

The rim (:func:`estimate_rim`) is the highest z-slice that holds at least a threshold of points
(the seed paper): the handle can rise above the rim, so "the highest points" would find the
handle instead. The threshold is relative to the fullest slice as well as absolute: the rim's top
face, seen from above, fills its slice far more than a wire handle lying across the bucket fills
any. The rim top is then refined to the strongest horizontal-surface peak in that slice, a circle
fit gives centre and radius, and the radial spread of the rim's top face gives its thickness,
which decides the branch: thin enough for the gripper -> grasp the rim, else hug the bucket. Its
parameters are the ``rim`` section of ``configs/perception.yaml``.

Two more features serve the hands (:func:`bucket_view`):

- ``lip_bottom_m``: the lowest point of the rim's outer face. A hug goes just under it, so a
  slipping bucket still hangs on the hands by its lip; a thick lip hides the wall below it from
  the cameras (they look down at 45 degrees), so the outer face is what can be measured.
- ``handle_clutter``: per direction round the rim, how many points stand where the fingers of a
  rim grasp would go but are not rim (the handle's wire lies across the rim on one side). A rim
  grasp picks the opposite pair of directions with the least clutter.

:func:`bucket_points` cuts the bucket out of an observation the way the policy does
(:func:`~az_manipulator.perception.objects.object_cloud`); the figures and tests use it too.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from az_manipulator.perception.cloud import as_points
from az_manipulator.perception.objects import observed_object_cloud
from az_manipulator.perception.config import RimConfig, default_config
from az_manipulator.policies.bucket.config import BucketPerceptionParams


# ---------------------------------------------------------------------- the rim
@dataclass(frozen=True)
class RimEstimate:
    seen: bool
    height_m: float = float("nan")  # world z of the rim's top
    centre_m: np.ndarray | None = None  # (3,) circle centre at rim height
    radius_m: float = float("nan")  # to the middle of the rim
    thickness_m: float = float("nan")  # radial, outer minus inner edge
    graspable: bool = False  # thickness <= thin_rim_max_m: grasp; otherwise hug
    n_points: int = 0  # points in the rim slice
    ring: bool = False  # the rim slice passed the ring test (asked for: min_sectors > 0)


def bucket_points(obs: dict, p: BucketPerceptionParams | None = None) -> np.ndarray:
    """The bucket's points in a MoveBucket observation, cut exactly as the policy cuts them
    (:func:`~az_manipulator.perception.objects.object_cloud` with the ``default`` variant's
    ``perception`` section unless ``p`` is given): what the figures, tests and object statistics
    measure is what the policy sees."""
    return observed_object_cloud(obs, p or default_perception())


@functools.lru_cache(maxsize=1)
def default_perception() -> BucketPerceptionParams:
    from az_manipulator.policies.bucket.config import MoveBucketConfig

    return MoveBucketConfig.load("default").perception


def fit_circle(xy: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Algebraic least-squares circle (Kasa fit): (centre (2,), radius) or None if degenerate."""
    if len(xy) < 3:
        return None
    a = np.column_stack([2 * xy, np.ones(len(xy))])
    b = np.sum(xy ** 2, axis=1)
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    centre = sol[:2]
    r2 = sol[2] + centre @ centre
    if not np.isfinite(r2) or r2 <= 0:
        return None
    return centre, float(np.sqrt(r2))


RING_SECTORS = 12  # directions round the bucket's axis a rim slice's coverage is counted in
RING_MIN_RADIUS = 0.5  # ... from its points at least this share of the bucket's radius out


def ring_sectors(slice_xy: np.ndarray, centre_xy: np.ndarray, radius_m: float) -> int:
    """How many of :data:`RING_SECTORS` directions round ``centre_xy`` a slice's points cover,
    counting those at least :data:`RING_MIN_RADIUS` of ``radius_m`` out: a rim is a ring seen
    nearly all round from above; a handle standing over the bucket is a line across it."""
    rel = slice_xy - centre_xy
    out = np.linalg.norm(rel, axis=1) >= RING_MIN_RADIUS * radius_m
    if not np.any(out):
        return 0
    k = ((np.arctan2(rel[out, 1], rel[out, 0]) + np.pi) / (2 * np.pi) * RING_SECTORS).astype(int) % RING_SECTORS
    return int(len(np.unique(k)))


def estimate_rim(points, cfg: RimConfig | None = None, min_sectors: int = 0) -> RimEstimate:
    """Rim of the bucket whose points (metres, world frame, floor and robot removed) are given.

    ``min_sectors`` > 0: the rim slice must also be a ring, its points covering at least that many
    of :data:`RING_SECTORS` directions round the bucket (a tall handle's grip can fill a slice
    above a thin rim's); 0: the seed's rule, the highest slice full enough."""
    cfg = cfg or default_config().rim
    p = as_points(points)
    if len(p) < cfg.min_points:
        return RimEstimate(False)
    z = p[:, 2]
    top = z.max()
    # Slices downwards from the top, a half-slice apart so the rim cannot straddle a boundary.
    n_slices = 2 * (int(np.ceil((top - z.min()) / cfg.slice_m)) + 1)
    his = top - np.arange(n_slices) * cfg.slice_m / 2
    counts = np.array([np.count_nonzero((z > hi - cfg.slice_m) & (z <= hi)) for hi in his])
    need = max(cfg.slice_min_points, cfg.slice_min_fraction_of_peak * counts.max())
    full = np.flatnonzero(counts >= need)
    if len(full) == 0:
        return RimEstimate(False)
    pick, ring = full[0], False
    if min_sectors > 0:
        lo_xy, hi_xy = np.percentile(p[:, :2], [2, 98], axis=0)
        centre_xy, radius = (lo_xy + hi_xy) / 2, float(np.max(hi_xy - lo_xy)) / 2
        rings = [i for i in full if ring_sectors(p[(z > his[i] - cfg.slice_m) & (z <= his[i]), :2], centre_xy,
                                                 radius) >= min_sectors]
        pick, ring = (rings[0], True) if rings else (pick, False)  # no ring at all: the seed's rule
    rim_lo = his[pick] - cfg.slice_m
    window = p[(z > rim_lo - cfg.slice_m / 2) & (z <= rim_lo + 1.5 * cfg.slice_m)]
    height = _top_surface_height(window[:, 2], cfg)
    upper = p[(z > height - cfg.slice_m) & (z <= height + cfg.top_band_m)]
    circle = fit_circle(upper[:, :2])
    if circle is None:
        return RimEstimate(False)
    centre, radius = circle
    if not cfg.min_radius_m <= radius <= cfg.max_radius_m:
        return RimEstimate(False, n_points=len(upper))
    band = p[np.abs(z - height) <= cfg.top_band_m]
    r = np.linalg.norm(band[:, :2] - centre, axis=1)
    r = r[np.abs(r - radius) <= max(0.05, 0.3 * radius)]  # drop handle / ball points in the band
    if len(r) < 3:
        return RimEstimate(False, n_points=len(upper))
    lo_p, hi_p = cfg.thickness_percentiles
    r_lo, r_hi = np.percentile(r, [lo_p, hi_p])
    # Points cover the top face about evenly across its width, so the percentile range is that
    # share of the width (percentiles resist stray wall and handle points; extremes would not).
    thickness = float((r_hi - r_lo) / ((hi_p - lo_p) / 100.0))
    return RimEstimate(True, float(height), np.array([centre[0], centre[1], height]), float((r_lo + r_hi) / 2),
                       thickness, thickness <= cfg.thin_rim_max_m, int(len(upper)), ring)


def _top_surface_height(z: np.ndarray, cfg: RimConfig) -> float:
    """The highest strong peak of a fine z histogram: a horizontal face gives many points at one
    height, walls spread evenly, a handle adds only a few."""
    step = cfg.top_band_m / 2
    edges = np.arange(z.min(), z.max() + 2 * step, step)
    counts, edges = np.histogram(z, bins=edges)
    strong = np.flatnonzero(counts >= 0.5 * counts.max())
    k = strong[-1]
    sel = (z >= edges[max(k - 1, 0)]) & (z <= edges[min(k + 2, len(edges) - 1)])
    return float(np.median(z[sel]))


# ---------------------------------------------------------------------- one step's view of the bucket
TOP_PERCENTILE = 98.0  # the bucket's top: this percentile of its points' heights (a few strays above it)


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
    upright: bool = False  # the rim is a hollow ring (asked for: rim_min_sectors > 0)
    top_z: float = float("nan")  # the top of the bucket's points (their TOP_PERCENTILE z): rim or handle


def bucket_view(points: np.ndarray, p: BucketPerceptionParams, rim_cfg: RimConfig | None = None) -> BucketView:
    rim_cfg = rim_cfg or default_config().rim
    rim: RimEstimate = estimate_rim(points, rim_cfg, p.rim_min_sectors)
    if not rim.seen:
        return BucketView(False, n_points=len(points))
    c = rim.centre_m[:2]
    inner, outer = rim.radius_m - rim.thickness_m / 2, rim.radius_m + rim.thickness_m / 2
    rel = points[:, :2] - c
    r = np.linalg.norm(rel, axis=1)
    dz = points[:, 2] - rim.height_m
    angles, clutter = _handle_clutter(rel, r, dz, inner, outer, p)
    return BucketView(True, c.copy(), rim.height_m, inner, outer, rim.thickness_m, rim.graspable,
                      _lip_bottom(r, dz, outer, rim.height_m, p), angles, clutter, len(points),
                      rim.ring and _centre_share(r, dz, rim, rim_cfg) <= p.upright_max_centre_share,
                      float(np.percentile(points[:, 2], TOP_PERCENTILE)))


def _centre_share(r: np.ndarray, dz: np.ndarray, rim: RimEstimate, cfg: RimConfig) -> float:
    """Share of the rim band's points within half the rim's radius of its centre."""
    band = np.abs(dz) <= cfg.top_band_m
    return float(np.mean(r[band] < 0.5 * rim.radius_m)) if np.any(band) else 1.0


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
