"""Where the chair is, from the challenge point cloud, in every phase of PushChair.

Two views need two estimators:

- From behind, before the robot touches the chair, :func:`estimate_chair_frame` (PCA of the
  backrest, bounding-box centre; ``az_manipulator.perception.chair``) sees the backrest and
  gives the chair's axes and a centre. Its centre has a bias along the front axis (the backrest
  leans back by different amounts), which matters little there: it only aims the approach.
- Once the robot has the chair between its arms, the cameras (on the base, 2 m up, 45 degrees
  down) look over the backrest onto the seat: the backrest drops out of view and PCA of "the
  upper points" picks the wrong axis. The seat's top face is seen instead. Its front edge and its
  two sides are in view (the backrest hides the rear part), so :func:`seat_estimate` finds the
  seat's turn as the one that makes the seat narrowest side to side (a rectangle is narrowest
  when aligned) and puts the centre the seat's usual half depth behind the front edge, in the
  middle between the sides. The chair's root (the column, what the task measures) lies under the
  seat, about that far behind the front edge: office seats are 0.44-0.52 m deep and sit up to a
  few centimetres ahead of the column.

:func:`~az_manipulator.policies.dual_arm.object_points` is the fast cut of the raw cloud both use (192000 points a step at the
full camera size: boolean masks, nothing slower).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from az_manipulator.perception.chair import ChairFrame, estimate_chair_frame
from az_manipulator.policies.chair_bucket_motion import to_robot, to_world


@dataclass(frozen=True)
class ChairPerceptionParams:
    min_z_m: float  # object points: above this (floor and the target marker's lower half out)
    max_z_m: float  # ... and below this (nothing of a chair is higher)
    max_range_m: float  # ... and this close to the base (the rest of the scene is empty floor)
    cluster_cell_m: float  # connected-component grid that isolates the chair from stray points
    min_points: int  # fewer object points: "not seen"
    seat_band_m: list  # seat-top search: heights [low, high] above the floor
    seat_bin_m: float  # histogram bin of the seat-top search
    seat_half_thickness_m: float  # points this close to the seat-top height belong to its face
    seat_min_points: int
    seat_box_m: list  # seat search region in the robot frame: [x_min, x_max, |y| max]
    seat_width_range_m: list  # a plausible seat is this wide (else it is not the seat) ...
    seat_min_depth_m: float  # ... and shows at least this much of its depth
    view_cut_margin_m: float  # outline edges this close to the nearest seen point are the camera's cut
    min_edge_length_m: float  # seat outline edges must add up to this for a turn estimate
    front_edge_depth_m: float  # points this close to the front edge give its ends
    front_to_root_m: float  # chair root this far behind the seat's front edge
    seat_max_ahead_m: float  # a seat centre farther ahead than this is a glimpse, not a view
    tilt_min_spread_m: float  # seat tilt only from a face this wide (2 sigma) in every direction
    extent_percentile: float  # edges as robust percentiles of the points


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
    """From behind: the perception module's PCA chair frame."""
    frame: ChairFrame = estimate_chair_frame(points, q[:2], frame_cfg)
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
    return ChairView(True, centre, float(q[2] + turn), "seat", tilt, n_points=len(face), **_near_and_rear(points, q))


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
