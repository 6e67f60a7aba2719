"""STAND-IN for ``az_manipulator.perception``: the minimal cabinet features the cabinet
policies need, from the challenge point cloud, cheap enough for every step.

The perception module has since landed (HandleAccumulator, sample_antipodal_grasps,
OpeningTracker). Measured on recorded cabinet observations at full resolution (this shared
2-core machine), one step of it costs split_observation ~32 ms, HandleAccumulator.add ~17 ms,
door_opening ~24 ms (RANSAC every step) and sample_antipodal_grasps ~190 ms (p99 > 1 s),
against an act() budget of p50 10 ms / p99 60 ms with IK included. So this module stays the
runtime path until the perception module has a per-step fast path; the policies only use it
through :class:`~az_manipulator.policies.cabinet_scene.CabinetScene`, which is the one place to
switch.

Pure numpy, world frame, metres and radians. The cabinet's front faces -x, so a closed
door or drawer is approached along +x and its front lies in a y-z plane.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from az_manipulator.policies.cabinet_config import GraspParams, HandlePerception

APPROACH_CLOSED = np.array([1.0, 0.0, 0.0])  # into a closed front
MAX_LINK_POINTS = 4000  # link points kept a step (evenly strided): plenty for a front's geometry


def target_points(pointcloud: dict, handle_col: int, link_col: int) -> tuple[np.ndarray, np.ndarray]:
    """(handle points, target-link points without the handle), finite, from one observation.

    One pass over the full cloud (192k points at full resolution) picks the few thousand
    masked rows; everything after works on those. NaN / inf rows are dropped: a bad depth
    pixel must not poison a centroid."""
    seg = np.asarray(pointcloud["seg"], dtype=bool)
    rows = np.flatnonzero(seg[:, handle_col] | seg[:, link_col])
    pts = np.asarray(pointcloud["xyz"][rows], dtype=np.float64)
    sub = seg[rows]
    ok = np.isfinite(pts).all(axis=1)
    handle = pts[ok & sub[:, handle_col]]
    link = pts[ok & ~sub[:, handle_col]]
    if len(link) > MAX_LINK_POINTS:
        link = link[:: int(np.ceil(len(link) / MAX_LINK_POINTS))]
    return handle, link


class PointAccumulator:
    """Merges points of a static part over steps: the first frames see a handle from far away
    and hold a dozen points. De-duplicated on a voxel grid so a still camera adds nothing."""

    def __init__(self, voxel_m: float, max_points: int):
        self.voxel_m, self.max_points = voxel_m, max_points
        self.reset()

    def reset(self) -> None:
        self._points = np.zeros((0, 3))
        self._keys = np.zeros(0, np.int64)
        self.steps_seen = 0

    def _key(self, pts: np.ndarray) -> np.ndarray:
        cells = np.floor(pts / self.voxel_m).astype(np.int64) + (1 << 20)  # 21 bits an axis: +-2^20 voxels
        return (cells[:, 0] << 42) | (cells[:, 1] << 21) | cells[:, 2]

    def add(self, pts: np.ndarray) -> None:
        if len(pts) == 0:
            return
        self.steps_seen += 1
        keys = self._key(pts)
        keys, first = np.unique(keys, return_index=True)
        fresh = ~np.isin(keys, self._keys)
        self._points = np.concatenate([self._points, pts[first[fresh]]])[-self.max_points:]  # oldest dropped
        self._keys = np.concatenate([self._keys, keys[fresh]])[-self.max_points:]

    @property
    def points(self) -> np.ndarray:
        return self._points

    def __len__(self) -> int:
        return len(self._points)


@dataclass(frozen=True, eq=False)
class HandleEstimate:
    """The target handle on a closed front (world frame, metres)."""
    centroid: np.ndarray  # (3,)
    front_x_m: float  # the handle surface nearest the robot
    face_x_m: float  # the door/drawer front face behind it
    extent_y_m: float  # robust extents in the front plane
    extent_z_m: float
    n_points: int
    ready: bool  # merged enough (min points or min steps)

    @property
    def depth_m(self) -> float:
        return self.face_x_m - self.front_x_m

    def is_round(self, ratio: float) -> bool:
        """A knob: in-plane extents within ``ratio`` of each other."""
        ey, ez = self.extent_y_m, self.extent_z_m
        return max(ey, ez) < ratio * max(min(ey, ez), 1e-3)


@dataclass(frozen=True, eq=False)
class GraspCandidate:
    """A gripper pose on the handle: TCP ``position``, fingers closing along ``closing_axis``,
    approaching along ``approach_axis`` (unit vectors, world). Lower ``score`` is better."""
    position: np.ndarray
    closing_axis: np.ndarray
    approach_axis: np.ndarray
    score: float
    label: str


def estimate_handle(handle_pts: np.ndarray, link_pts: np.ndarray, steps_seen: int,
                    cfg: HandlePerception) -> HandleEstimate | None:
    if len(handle_pts) == 0:
        return None
    lo, hi = np.percentile(handle_pts, [2, 98], axis=0)
    # The middle of the extent, not the mean: the camera sees one side of a knob or bar, which
    # pulls the mean towards it (~5 mm on a 28 mm ball).
    c = (lo + hi) / 2
    front_x = float(np.percentile(handle_pts[:, 0], 5))
    near = link_pts[np.hypot(link_pts[:, 1] - c[1], link_pts[:, 2] - c[2]) < cfg.face_radius_m] \
        if len(link_pts) else link_pts
    # The face around the handle; without link points, the handle's rear end (its posts touch the face).
    face_x = float(np.median(near[:, 0])) if len(near) >= 5 else float(np.percentile(handle_pts[:, 0], 95))
    ready = len(handle_pts) >= cfg.min_points or steps_seen >= cfg.min_steps
    return HandleEstimate(c, front_x, max(face_x, front_x), float(hi[1] - lo[1]), float(hi[2] - lo[2]),
                          len(handle_pts), ready)


def grasp_candidates(handle: HandleEstimate, handle_pts: np.ndarray, cfg: GraspParams,
                     round_ratio: float) -> list[GraspCandidate]:
    """Antipodal-style candidates on a closed front: centres along the handle's long axis, fingers
    closing across it (or, penalised, along it where the handle is narrow enough), ranked by
    distance to the centroid (the seed's ranking)."""
    ey, ez = handle.extent_y_m, handle.extent_z_m
    round_handle = handle.is_round(round_ratio)
    long_axis = 1 if ey >= ez else 2  # world index: y (horizontal handle) or z (vertical)
    cross_axis = 3 - long_axis
    half_len = max(ey, ez) / 2
    steps = [0.0]
    k = 1
    while k * cfg.along_step_m <= cfg.along_fraction * half_len:
        steps += [k * cfg.along_step_m, -k * cfg.along_step_m]
        k += 1
    if round_handle:  # a knob: either way, the configured one first
        cross_axis = 1 if cfg.knob_closing == "horizontal" else 2
        long_axis = 3 - cross_axis
    out = []
    for closing in (cross_axis, long_axis):
        penalty = 0.0 if closing == cross_axis else (cfg.cross_penalty_m if not round_handle else cfg.along_step_m / 2)
        axis = np.zeros(3)
        axis[closing] = 1.0
        for s in steps:
            centre = handle.centroid.copy()
            centre[long_axis] += s
            slab = handle_pts[np.abs(handle_pts[:, long_axis] - centre[long_axis]) < cfg.slab_m]
            if len(slab) < 2 or closing == long_axis:
                slab = handle_pts  # closing along the handle: the fingers must span all of it
            width = float(np.ptp(slab[:, closing]))
            if width > cfg.max_opening_m:
                continue  # antipodal test: the fingers must span the part they close on
            centre[closing] = float((slab[:, closing].max() + slab[:, closing].min()) / 2)
            front = float(np.percentile(slab[:, 0], 5))
            # A bar seen from the front is about as deep as it is wide. Hook: pads just behind it
            # (a lip has no space behind: the face limit turns the hook into a pinch on its rear).
            deep = width + cfg.hook_behind_m if cfg.style == "hook" else width / 2 + cfg.depth_m
            centre[0] = max(min(front + deep, handle.face_x_m - cfg.face_clearance_m), front)
            out.append(GraspCandidate(centre, axis, APPROACH_CLOSED.copy(), abs(s) + penalty,
                                      f"{'yz'[closing - 1]}-closing@{s:+.2f}"))
    out.sort(key=lambda g: g.score)
    return out[:cfg.max_candidates]


def grasp_rotation(approach: np.ndarray, closing: np.ndarray, current: np.ndarray | None) -> np.ndarray:
    """TCP rotation (columns = TCP axes in the world): +z along ``approach``, fingers (y) along
    ``closing``. The gripper is symmetric, so of the two rolls the one nearer ``current``."""
    z = approach / np.linalg.norm(approach)
    y = closing - z * float(np.dot(closing, z))
    y /= np.linalg.norm(y)
    R = np.column_stack([np.cross(y, z), y, z])
    if current is not None:
        flipped = np.column_stack([-R[:, 0], -R[:, 1], R[:, 2]])
        if np.trace(current.T @ flipped) > np.trace(current.T @ R):
            R = flipped
    return R


# ------------------------------------------------------------------ door / drawer state
def front_x(link_pts: np.ndarray) -> float | None:
    """x of the target link's front (its most robot-facing points: the front face, not the
    drawer's sides that an opened drawer shows)."""
    return float(np.percentile(link_pts[:, 0], 5)) if len(link_pts) >= 5 else None


@dataclass(frozen=True)
class Hinge:
    """A door's vertical hinge line, as seen on the closed door."""
    x_m: float
    y_m: float
    open_sign: float  # the door turns about world +z by open_sign * angle (left hinge, +y: -1)
    width_m: float  # hinge to free edge


def estimate_hinge(link_pts: np.ndarray, handle_centroid: np.ndarray, face_x_m: float,
                   panel_thickness_m: float) -> Hinge | None:
    """The hinge is on the door's outer edge farther from the handle (handles sit near the free edge)."""
    if len(link_pts) < 10:
        return None
    y_lo, y_hi = np.percentile(link_pts[:, 1], [0.5, 99.5])
    left = abs(handle_centroid[1] - y_lo) < abs(handle_centroid[1] - y_hi)  # handle low-y: hinge high-y (left)
    y_hinge = float(y_hi if left else y_lo)
    return Hinge(face_x_m + panel_thickness_m, y_hinge, -1.0 if left else 1.0, float(y_hi - y_lo))


def rotate_about_hinge(p: np.ndarray, hinge: Hinge, angle: float) -> np.ndarray:
    """Point(s) ``p`` ((3,) or (N, 3), world) carried by the door from closed to ``angle`` (rad)."""
    a = hinge.open_sign * angle
    c, s = np.cos(a), np.sin(a)
    out = np.array(p, dtype=float)
    dx, dy = out[..., 0] - hinge.x_m, out[..., 1] - hinge.y_m
    out[..., 0] = hinge.x_m + c * dx - s * dy
    out[..., 1] = hinge.y_m + s * dx + c * dy
    return out


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def panel_direction(link_pts: np.ndarray, hinge: Hinge, min_radius_m: float) -> float | None:
    """Bearing (rad, world) of the door panel's width direction, pointing from the hinge out.

    The panel's principal axis in the ground plane, not the bearing of its points: a 2 cm thick
    panel seen from its front when closed and from its back when wide open would shift a
    bearing by twice its thickness's angle (~10 deg at 0.25 m); its axis does not move.
    Points near the hinge are left out (the hinge edge is seen from odd angles).
    """
    if len(link_pts) < 5:
        return None
    d = link_pts[:, :2] - np.array([hinge.x_m, hinge.y_m])
    r = np.hypot(d[:, 0], d[:, 1])
    far = r > max(min_radius_m, 0.3 * float(np.percentile(r, 95)))
    if far.sum() < 5:
        return None
    pts = d[far]
    centred = pts - pts.mean(0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    axis = vt[0]
    if np.dot(axis, pts.mean(0)) < 0:  # out from the hinge
        axis = -axis
    return float(np.arctan2(axis[1], axis[0]))


def door_angle(link_pts: np.ndarray, hinge: Hinge, closed_direction: float, min_radius_m: float) -> float | None:
    """Opening angle (rad): how far the panel's direction has turned from ``closed_direction``."""
    now = panel_direction(link_pts, hinge, min_radius_m)
    if now is None:
        return None
    return float(hinge.open_sign * np.angle(np.exp(1j * (now - closed_direction))))
