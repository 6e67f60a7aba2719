"""Where the chair is, from the challenge point cloud, in every phase of PushChair.

Two views need two estimators:

- From behind, before the robot touches the chair, :func:`estimate_chair_frame` sees the
  backrest and gives the chair's axes and a centre (below). Its centre has a bias along the front
  axis (the backrest leans back by different amounts), which matters little there: it only aims
  the approach.
- Once the robot has the chair between its arms, the cameras (on the base, 2 m up, 45 degrees
  down) look over the backrest onto the seat: the backrest drops out of view and PCA of "the
  upper points" picks the wrong axis. The seat's top face is seen instead. Its front edge and its
  two sides are in view (the backrest hides the rear part), so :func:`seat_estimate` finds the
  seat's turn as the one that makes the seat narrowest side to side (a rectangle is narrowest
  when aligned) and puts the centre the seat's usual half depth behind the front edge, in the
  middle between the sides. The chair's root (the column, what the task measures) lies under the
  seat, about that far behind the front edge: office seats are 0.44-0.52 m deep and sit up to a
  few centimetres ahead of the column.

The backrest frame (:func:`estimate_chair_frame`): the robot sees the chair mostly from behind,
so the plain mean of its points lies too far back (seed paper: 0.11 m error against 0.038 m for
this method). Instead the backrest (the chair's upper points) gives the chair's axes in the
ground plane by PCA: its long axis is the backrest's width, the perpendicular is front-back. The
centre is the middle of the chair's bounding box along both axes; the seat faces away from the
backrest. Seen from straight behind, the backrest hides the seat and the base, so the visible box
is only as deep as the backrest. The centre along the front axis is then taken as at least half a
typical chair footprint (``footprint_depth_m``) in front of the rearmost point: the box middle
when the chair shows more depth than that, the prior otherwise. Its parameters are the ``chair``
section of ``configs/perception.yaml``.

:func:`chair_points` cuts the chair out of an observation the way the policy does
(:func:`~az_manipulator.perception.objects.object_cloud`); the figures and tests use it too.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from az_manipulator.perception.cloud import as_points, pca, robust_range
from az_manipulator.perception.objects import observed_object_cloud
from az_manipulator.perception.config import ChairConfig, default_config
from az_manipulator.planar import to_robot, to_world
from az_manipulator.policies.chair.config import ChairPerceptionParams
from az_manipulator.robot_geometry import BASE_XY, BASE_YAW


# ---------------------------------------------------------------------- from behind: the backrest frame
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


def chair_points(obs: dict, p: ChairPerceptionParams | None = None) -> np.ndarray:
    """The chair's points in a PushChair observation, cut exactly as the policy cuts them
    (:func:`~az_manipulator.perception.objects.object_cloud` with the ``default`` variant's
    ``perception`` section unless ``p`` is given): what the figures and tests measure is what
    the policy sees."""
    return observed_object_cloud(obs, p or default_perception())


@functools.lru_cache(maxsize=1)
def default_perception() -> ChairPerceptionParams:
    from az_manipulator.policies.chair.config import PushChairConfig

    return PushChairConfig.load("default").perception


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


# ---------------------------------------------------------------------- per step: one view of the chair
@dataclass(frozen=True)
class ChairView:
    """One step's chair estimate (world frame, metres and radians)."""
    seen: bool
    centre_xy: np.ndarray | None = None
    front_yaw: float = float("nan")  # direction the seat faces
    source: str = ""  # "seat" (seen from above) | "frame" (backrest PCA, from behind)
    tilt_rad: float = float("nan")  # tilt of the seat's top face (seat view only)
    nearest_m: float = float("nan")  # distance base -> nearest chair point (xy)
    rear_ahead_m: float = float("nan")  # robot-frame x of the chair's rear in front of the base
    n_points: int = 0


def frame_estimate(points: np.ndarray, q: np.ndarray, frame_cfg=None) -> ChairView:
    """From behind: the backrest frame (:func:`estimate_chair_frame`) as one step's view."""
    frame: ChairFrame = estimate_chair_frame(points, q[BASE_XY], frame_cfg)
    if not frame.seen:
        return ChairView(False, n_points=len(points))
    return ChairView(True, frame.centre_m[:2].copy(), float(frame.heading_rad), "frame", n_points=len(points),
                     **_near_and_rear(points, q))


def _near_and_rear(points: np.ndarray, q: np.ndarray) -> dict:
    rel = to_robot(q, points[:, :2])
    ahead = rel[(rel[:, 0] > 0) & (np.abs(rel[:, 1]) < 0.2)]
    return {"nearest_m": float(np.min(np.linalg.norm(rel, axis=1))) if len(rel) else float("nan"),
            "rear_ahead_m": float(np.percentile(ahead[:, 0], 2)) if len(ahead) > 5 else float("nan")}


def seat_estimate(points: np.ndarray, q: np.ndarray, p: ChairPerceptionParams) -> ChairView:
    """From above and behind (the chair between the arms): the seat's top face; see the module text."""
    rel = to_robot(q, points)
    x_min, x_max, y_max = p.seat_box_m
    box = rel[(rel[:, 0] > x_min) & (rel[:, 0] < x_max) & (np.abs(rel[:, 1]) < y_max)]
    lo, hi = p.seat_band_m
    band = box[(box[:, 2] > lo) & (box[:, 2] < hi)]
    if len(band) < p.seat_min_points:
        return ChairView(False, n_points=len(band))
    # The seat top is a horizontal face: the fullest height bin. Walls and posts spread out.
    edges = np.arange(lo, hi + p.seat_bin_m, p.seat_bin_m)
    counts, edges = np.histogram(band[:, 2], bins=edges)
    k = int(np.argmax(counts))
    peak = band[(band[:, 2] >= edges[k]) & (band[:, 2] < edges[k + 1]), 2]
    seat_z = float(np.median(peak))
    flat = band[np.abs(band[:, 2] - seat_z) <= p.seat_half_thickness_m]
    if len(flat) < p.seat_min_points:
        return ChairView(False, n_points=len(flat))
    face, tilt = _seat_plane(flat, box, p)
    turn = seat_turn(face[:, :2], p)
    if turn is None:
        return ChairView(False, n_points=len(face))
    c, s = np.cos(turn), np.sin(turn)
    x = c * face[:, 0] + s * face[:, 1]  # seat-aligned coordinates
    y = -s * face[:, 0] + c * face[:, 1]
    pct = p.extent_percentile
    front = float(np.percentile(x, 100 - pct))
    if front - float(np.percentile(x, pct)) < p.seat_min_depth_m:
        return ChairView(False, n_points=len(face))  # a strip: the backrest's lower edge seen from behind
    edge = y[x > front - p.front_edge_depth_m]  # the front edge: the far side, always in view
    if len(edge) < 5:
        return ChairView(False, n_points=len(face))
    y_lo, y_hi = np.percentile(edge, [pct, 100 - pct])
    w_min, w_max = p.seat_width_range_m
    if not w_min <= y_hi - y_lo <= w_max:
        return ChairView(False, n_points=len(face))
    centre_seat = np.array([front - p.front_to_root_m, (y_lo + y_hi) / 2])
    centre_rel = np.array([c * centre_seat[0] - s * centre_seat[1], s * centre_seat[0] + c * centre_seat[1]])
    if centre_rel[0] > p.seat_max_ahead_m:
        return ChairView(False, n_points=len(face))
    centre = to_world(q, centre_rel)
    return ChairView(True, centre, float(q[BASE_YAW] + turn), "seat", tilt, n_points=len(face),
                     **_near_and_rear(points, q))


def seat_turn(xy: np.ndarray, p: ChairPerceptionParams) -> float | None:
    """The seat face's turn relative to the robot (radians, within +-45 degrees), from the edges
    of its outline. The cameras' field of view cuts the face off on a line across the robot's
    front (robot-frame x near its smallest value); those edges are the camera's, not the seat's,
    and are left out. Edge directions count modulo 90 degrees (a rectangle's four sides agree),
    weighted by length."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(xy)
    except (QhullError, ValueError):
        return None
    corners = xy[hull.vertices]  # counter-clockwise
    nxt = np.roll(corners, -1, axis=0)
    cut = xy[:, 0].min() + p.view_cut_margin_m
    seat_edge = (corners[:, 0] > cut) | (nxt[:, 0] > cut)
    d = (nxt - corners)[seat_edge]
    length = np.linalg.norm(d, axis=1)
    if length.sum() < p.min_edge_length_m:
        return None
    angle4 = 4.0 * np.arctan2(d[:, 1], d[:, 0])  # x4: 90-degree turns map onto one direction
    mean = np.arctan2(np.sum(length * np.sin(angle4)), np.sum(length * np.cos(angle4))) / 4.0
    return float(mean)


def _seat_plane(flat: np.ndarray, box: np.ndarray, p: ChairPerceptionParams, rounds: int = 2,
                keep_share: float = 0.7) -> tuple[np.ndarray, float]:
    """The seat's face and its tilt. A plane z = a x + b y + c is fitted to the flat band the face
    was found in, then refitted to the points near that plane within a wider region: a tilted
    face leaves the flat band (only a strip of it is in there), so the band alone would read the
    seat as level and cut it to a strip. Tilt NaN when the refits wander off the face (the final
    plane keeps less than ``keep_share`` of the band's points) or the face is a sliver (its slope
    is then known along the sliver only); the band is then the face."""
    pts = flat
    sol = np.zeros(3)
    centre = flat[:, :2].mean(0)
    near_seat = box[np.linalg.norm(box[:, :2] - centre, axis=1) < p.seat_width_range_m[1] / 2]
    for _ in range(rounds + 1):
        a = np.column_stack([pts[:, 0], pts[:, 1], np.ones(len(pts))])
        sol, *_ = np.linalg.lstsq(a, pts[:, 2], rcond=None)
        plane_z = near_seat[:, 0] * sol[0] + near_seat[:, 1] * sol[1] + sol[2]
        nxt = near_seat[np.abs(near_seat[:, 2] - plane_z) <= p.seat_half_thickness_m]
        if len(nxt) < p.seat_min_points:
            break
        pts = nxt
    on_plane = np.abs(flat[:, 0] * sol[0] + flat[:, 1] * sol[1] + sol[2] - flat[:, 2]) <= p.seat_half_thickness_m
    if np.count_nonzero(on_plane) < keep_share * len(flat):
        return flat, float("nan")
    spread = np.sqrt(np.maximum(np.linalg.eigvalsh(np.cov(pts[:, :2].T)), 0.0))
    if 2.0 * spread.min() < p.tilt_min_spread_m:
        return flat, float("nan")
    return pts, float(np.arctan(np.hypot(sol[0], sol[1])))
