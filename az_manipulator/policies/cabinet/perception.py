"""The cabinet handle from the challenge point cloud: the target's masked points, the handle
merged over steps, its estimate and the grasp candidates on it. Cheap enough for every step
(one pass over the cloud, then a few thousand points; the act() budget is p50 10 ms / p99 60 ms
with IK included).

Pure numpy, world frame (``p_W``), metres and radians. The cabinet's front faces -x, so a closed
door or drawer is approached along +x and its front lies in a y-z plane. How far the front has
opened: :mod:`.opening`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from az_manipulator.policies.cabinet.config import GraspParams, HandlePerception
from az_manipulator.policies.cabinet.grasp_sampler import antipodal_candidates
from az_manipulator.robot_geometry import FINGER_BOX_TCP

APPROACH_CLOSED = np.array([1.0, 0.0, 0.0])  # into a closed front
FINGER_THICKNESS_M = FINGER_BOX_TCP[1][1] - FINGER_BOX_TCP[0][1]  # a finger beyond its pad, along the closing axis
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

    def extent_across(self, closing_axis) -> float:
        """The extent the fingers close across on a line ``closing_axis``: y's for a line nearer y
        than z, else z's (the front plane's axes)."""
        a = np.abs(np.asarray(closing_axis, float))
        return self.extent_y_m if a[1] >= a[2] else self.extent_z_m

    def shape(self, round_ratio: float) -> str:
        """"knob", or the long axis of a bar in the front plane: "horizontal" (y) | "vertical" (z),
        as :func:`grasp_candidates` reads it."""
        if self.is_round(round_ratio):
            return "knob"
        return "horizontal" if self.extent_y_m >= self.extent_z_m else "vertical"


@dataclass(frozen=True, eq=False)
class GraspCandidate:
    """A gripper pose on the handle: TCP ``position``, fingers closing along ``closing_axis``,
    approaching along ``approach_axis`` (unit vectors, world). Lower ``score`` is better."""
    position: np.ndarray
    closing_axis: np.ndarray
    approach_axis: np.ndarray
    score: float
    label: str
    room_to_hook: bool = True  # the pads fit behind the part (else they close on it: a pinch)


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
    """The grasp candidates of ``cfg.sampler``: ``axis_aligned`` (:func:`axis_aligned_candidates`,
    the seed's) or ``antipodal`` (:func:`.grasp_sampler.antipodal_candidates`, which falls back to
    the axis-aligned ones, labelled ``fallback(...)``, where the points are too few for normals)."""
    if cfg.sampler == "axis_aligned":
        return axis_aligned_candidates(handle, handle_pts, cfg, round_ratio)
    if cfg.sampler == "antipodal":
        return antipodal_candidates(
            handle, handle_pts, cfg, round_ratio, GraspCandidate,
            lambda why: axis_aligned_candidates(handle, handle_pts, cfg, round_ratio, f"fallback({why}) "))
    raise ValueError(f"grasp.sampler {cfg.sampler!r}: allowed 'axis_aligned', 'antipodal'")


def axis_aligned_candidates(handle: HandleEstimate, handle_pts: np.ndarray, cfg: GraspParams,
                            round_ratio: float, label_prefix: str = "") -> list[GraspCandidate]:
    """Axis-aligned candidates on a closed front: centres along the handle's long axis (y or z),
    fingers closing across it (or, penalised, along it where the handle is narrow enough), ranked
    by distance to the centroid (the seed's ranking)."""
    ey, ez = handle.extent_y_m, handle.extent_z_m
    round_handle = handle.is_round(round_ratio)
    long_axis = 1 if ey >= ez else 2  # world index: y (horizontal handle) or z (vertical)
    cross_axis = 3 - long_axis
    half_len = max(ey, ez) / 2
    middle = handle.centroid.copy()
    found = proud_grip(handle_pts, handle.face_x_m, long_axis, cfg)
    grip = None
    if found is not None:  # a grip on a flush mount: the candidates lie along the grip alone
        grip, lo_l, hi_l = found
        middle[long_axis], half_len = (lo_l + hi_l) / 2, (hi_l - lo_l) / 2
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
        part = handle_pts if grip is None else grip
        for s in steps:
            centre = middle.copy()
            centre[long_axis] += s
            slab = part[np.abs(part[:, long_axis] - centre[long_axis]) < cfg.slab_m]
            if len(slab) < 2 or closing == long_axis:
                slab = part  # closing along the handle: the fingers must span all of it
            # The antipodal test on a robust span: points merged from several viewpoints carry
            # strays off the part's edges. Centre and depth keep the full span (the hook's depth
            # from a trimmed span fell short on real door handles).
            lo, hi = np.percentile(slab[:, closing], [cfg.width_trim_pct, 100.0 - cfg.width_trim_pct])
            if hi - lo > cfg.max_opening_m:
                continue  # the fingers must span the part they close on
            width = float(np.ptp(slab[:, closing]))
            centre[closing] = float((slab[:, closing].max() + slab[:, closing].min()) / 2)
            front = float(np.percentile(slab[:, 0], 5))
            # A bar seen from the front is about as deep as it is wide. Hook: pads just behind it
            # (a lip has no space behind: the face limit turns the hook into a pinch on its rear).
            deep = width + cfg.hook_behind_m if cfg.style == "hook" else width / 2 + cfg.depth_m
            face = handle.face_x_m if grip is None else mount_front(handle_pts, handle.face_x_m, centre, closing,
                                                                    slab[:, closing], cfg)
            room = front + deep <= face - cfg.face_clearance_m
            centre[0] = max(min(front + deep, face - cfg.face_clearance_m), front)
            out.append(GraspCandidate(centre, axis, APPROACH_CLOSED.copy(), abs(s) + penalty,
                                      f"{label_prefix}{'yz'[closing - 1]}-closing@{s:+.2f}", cfg.style == "hook" and room))
    out.sort(key=lambda g: g.score)
    return out[:cfg.max_candidates]


MIN_GRIP_POINTS = 20  # fewer points standing off the face: no grip told apart from its mount


def proud_grip(handle_pts: np.ndarray, face_x: float, long_axis: int,
               cfg: GraspParams) -> tuple[np.ndarray, float, float] | None:
    """The handle points standing ``grip_standoff_m`` or more off the face, where they cover a
    stretch of the long axis ``along_step_m`` shorter than all of them: a grip on a mount plate
    flush with the door (a real refrigerator's 16 cm grip on a 46 cm plate, 4 mm proud: the
    candidates, centred on the whole, closed on the plate's edges). (grip points, and their 2nd and
    98th percentiles along the long axis), or None: no such mount (every procedural handle), the
    whole handle is the grip."""
    if cfg.grip_standoff_m is None:
        return None
    grip = handle_pts[handle_pts[:, 0] < face_x - cfg.grip_standoff_m]
    if len(grip) < MIN_GRIP_POINTS:
        return None
    full = np.ptp(np.percentile(handle_pts[:, long_axis], [2, 98]))
    lo, hi = np.percentile(grip[:, long_axis], [2, 98])
    return (grip, float(lo), float(hi)) if full - (hi - lo) > cfg.along_step_m else None


def mount_front(handle_pts: np.ndarray, face_x: float, centre: np.ndarray, closing: int,
                grip_span: np.ndarray, cfg: GraspParams) -> float:
    """Where the fingertips must stop short of at a grasp on a grip with a flush mount: the face,
    or the mount's front where it reaches out past the grip's sides within the open fingers'
    sweep (the fingers closing round the grip would land on it)."""
    long_axis = 3 - closing
    near = handle_pts[(np.abs(handle_pts[:, long_axis] - centre[long_axis]) < cfg.slab_m)
                      & (handle_pts[:, 0] >= face_x - cfg.grip_standoff_m)]
    c = near[:, closing]
    beside = (c < grip_span.min()) | (c > grip_span.max())
    swept = np.abs(c - centre[closing]) < cfg.max_opening_m / 2 + FINGER_THICKNESS_M
    mount = near[beside & swept]
    if len(mount) < 3:
        return face_x
    return min(face_x, float(np.percentile(mount[:, 0], 5)))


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
