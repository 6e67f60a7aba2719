"""Open detection for the cabinet tasks, from the target-link points (handle excluded).

* Drawers: how far the drawer front has moved along the front's initial outward normal. The
  front is the outermost slab (along that normal) holding a fair share of the link's points;
  an open drawer also shows its side walls and inside, which all lie behind the front.
* Doors: the door plane's normal against its initial normal gives the angle; the side the
  normal turns towards is the hinge side; the hinge line is where the two front planes, each
  moved back by the door's thickness, intersect (before the door has turned, it is the door's
  edge on the side away from the handle).

"Left" / "right" are as seen by someone facing the front from outside (looking along minus the
outward normal), the cabinet generator's convention.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cloud import as_points, robust_range
from .config import OpeningConfig, default_config
from .planes import Plane, fit_plane

UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class FrontReference:
    """The closed front, captured before anything moves."""

    seen: bool
    plane: Plane | None = None  # normal: outward, horizontal
    handle_centroid_m: np.ndarray | None = None
    tangent_range_m: tuple[float, float] | None = None  # link points along tangent = UP x normal
    hinge_direction: np.ndarray | None = None  # doors: unit, horizontal, from the door's middle to its hinge


@dataclass(frozen=True)
class DrawerOpening:
    seen: bool
    displacement_m: float = float("nan")  # along the initial outward normal; positive = pulled out
    n_front_points: int = 0


@dataclass(frozen=True)
class DoorOpening:
    seen: bool
    angle_rad: float = float("nan")  # >= 0
    hinge_side: str | None = None  # "left" | "right"
    hinge_direction: np.ndarray | None = None  # unit, horizontal, door middle -> hinge edge
    hinge_axis: np.ndarray | None = None  # unit, vertical: turning the initial normal about it by angle_rad gives the current one
    hinge_point_m: np.ndarray | None = None  # (3,) a point on the hinge line
    plane: Plane | None = None  # the current front plane, normal outward


def _horizontal_unit(v: np.ndarray) -> np.ndarray | None:
    h = np.array([v[0], v[1], 0.0])
    n = np.linalg.norm(h)
    return h / n if n > 1e-9 else None


def side_label(hinge_direction: np.ndarray, outward_normal: np.ndarray) -> str:
    left = np.cross(UP, -outward_normal)  # facing the front, looking along -normal
    return "left" if float(np.dot(hinge_direction, left)) > 0 else "right"


def capture_front(link_points, handle_points=None, viewpoint_m=None, kind: str = "drawer",
                  cfg: OpeningConfig | None = None) -> FrontReference:
    """Reference plane of the closed door/drawer front.

    The normal is oriented outward: towards the handle (it stands off the front), else towards
    ``viewpoint_m`` (e.g. the robot's camera). Doors also get their hinge side: away from the handle.
    """
    cfg = cfg or default_config().opening
    p = as_points(link_points)
    h = as_points(handle_points)
    if len(p) < cfg.min_points:
        return FrontReference(False)
    plane = fit_plane(p, cfg.ransac_inlier_m, cfg.ransac_iterations, cfg.seed, max_tilt_deg=cfg.plane_max_tilt_deg,
                      min_inliers=cfg.min_points)
    if not plane.seen:
        return FrontReference(False)
    handle_c = h.mean(0) if len(h) >= 3 else None
    if handle_c is not None:
        plane = plane.oriented_towards(handle_c - plane.point_m)
    elif viewpoint_m is not None:
        plane = plane.oriented_towards(np.asarray(viewpoint_m, float) - plane.point_m)
    else:
        return FrontReference(False)  # cannot tell outward from inward
    normal = _horizontal_unit(plane.normal)
    plane = Plane(True, plane.point_m, normal, plane.n_inliers, plane.rms_m)
    tangent = np.cross(UP, normal)
    on_front = np.abs(plane.signed_distance(p)) <= 3 * cfg.ransac_inlier_m
    t_range = robust_range((p[on_front] - plane.point_m) @ tangent, 1.0)
    hinge_dir = None
    if kind == "door" and handle_c is not None:
        middle = (t_range[0] + t_range[1]) / 2
        handle_t = float((handle_c - plane.point_m) @ tangent)
        hinge_dir = -tangent if handle_t > middle else tangent
    return FrontReference(True, plane, handle_c, t_range, hinge_dir)


def drawer_opening(ref: FrontReference, link_points, cfg: OpeningConfig | None = None) -> DrawerOpening:
    """Displacement of the drawer front from the reference, metres."""
    cfg = cfg or default_config().opening
    p = as_points(link_points)
    if not ref.seen or len(p) < cfg.min_points:
        return DrawerOpening(False)
    s = np.sort(ref.plane.signed_distance(p))
    need = max(cfg.min_points // 3, int(np.ceil(cfg.slab_min_fraction * len(s))))
    # For each point, how many points lie in the slab [s_i, s_i + slab]; the outermost start
    # whose slab holds enough is the front face.
    counts = np.searchsorted(s, s + cfg.slab_m, side="right") - np.arange(len(s))
    good = np.flatnonzero(counts >= need)
    if len(good) == 0:
        return DrawerOpening(False)
    start = s[good[-1]]
    face = s[(s >= start - cfg.slab_m / 2) & (s <= start + cfg.slab_m)]
    return DrawerOpening(True, float(np.median(face)), int(len(face)))


def door_opening(ref: FrontReference, link_points, handle_points=None, previous_normal=None,
                 cfg: OpeningConfig | None = None) -> DoorOpening:
    """Door angle, hinge side and hinge line against the reference.

    The current plane's outward side is the handle's side when handle points are given, else
    the side nearer ``previous_normal`` (tracking; default the reference normal): without the
    handle, angles past 90 degrees need that history.
    """
    cfg = cfg or default_config().opening
    p = as_points(link_points)
    h = as_points(handle_points)
    if not ref.seen or len(p) < cfg.min_points:
        return DoorOpening(False)
    plane = fit_plane(p, cfg.ransac_inlier_m, cfg.ransac_iterations, cfg.seed, max_tilt_deg=cfg.plane_max_tilt_deg,
                      min_inliers=cfg.min_points)
    if not plane.seen:
        return DoorOpening(False)
    n0 = ref.plane.normal
    guide = previous_normal if previous_normal is not None else n0
    if len(h) >= 3:
        plane = plane.oriented_towards(h.mean(0) - plane.point_m)
    else:
        plane = plane.oriented_towards(np.asarray(guide, float))
    n1 = _horizontal_unit(plane.normal)
    plane = Plane(True, plane.point_m, n1, plane.n_inliers, plane.rms_m)
    signed = float(np.arctan2(np.dot(np.cross(n0, n1), UP), np.dot(n0, n1)))
    angle = abs(signed)
    axis = UP * (1.0 if signed >= 0 else -1.0)
    tangent = np.cross(UP, n0)
    if angle >= np.radians(cfg.min_angle_for_hinge_deg):
        hinge_dir = tangent * np.sign(np.dot(n1, tangent))  # the normal turns towards the hinge
        # The hinge lies the door's thickness behind both front planes.
        a = np.array([n0[:2], n1[:2]])
        b = np.array([n0 @ ref.plane.point_m - cfg.door_thickness_m, n1 @ plane.point_m - cfg.door_thickness_m])
        xy = np.linalg.solve(a, b)
        hinge_point = np.array([xy[0], xy[1], ref.plane.point_m[2]])
    elif ref.hinge_direction is not None:
        hinge_dir = ref.hinge_direction
        lo, hi = ref.tangent_range_m
        edge = hi if float(np.dot(hinge_dir, tangent)) > 0 else lo
        hinge_point = ref.plane.point_m + edge * tangent - cfg.door_thickness_m * n0
    else:
        return DoorOpening(True, angle, None, None, axis, None, plane)
    return DoorOpening(True, angle, side_label(hinge_dir, n0), hinge_dir, axis, hinge_point, plane)


class OpeningTracker:
    """Remembers the closed front and measures the door/drawer against it.

    ``start`` once while the target is closed (it returns False until a reference is
    captured, and may be called again then); ``update`` every step afterwards.
    """

    def __init__(self, kind: str, cfg: OpeningConfig | None = None):
        if kind not in ("drawer", "door"):
            raise ValueError(f"kind must be 'drawer' or 'door', got {kind!r}")
        self.kind = kind
        self.cfg = cfg or default_config().opening
        self.reference = FrontReference(False)
        self._last_normal = None

    @property
    def started(self) -> bool:
        return self.reference.seen

    def start(self, link_points, handle_points=None, viewpoint_m=None) -> bool:
        self.reference = capture_front(link_points, handle_points, viewpoint_m, self.kind, self.cfg)
        self._last_normal = self.reference.plane.normal if self.reference.seen else None
        return self.reference.seen

    def update(self, link_points, handle_points=None) -> DrawerOpening | DoorOpening:
        if self.kind == "drawer":
            return drawer_opening(self.reference, link_points, self.cfg)
        out = door_opening(self.reference, link_points, handle_points, self._last_normal, self.cfg)
        if out.seen:
            self._last_normal = out.plane.normal
        return out
