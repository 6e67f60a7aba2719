"""How far the target has opened, from its points in the challenge cloud: a drawer's front
(its travel is along -x), a door's hinge line and the panel's turn about it. The door is seen on
its closed front once (hinge, closed direction); every step after measures its angle from the
panel's principal axis.

Pure numpy, world frame (``p_W``), metres and radians.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from az_manipulator.planar import turn_between, yaw_of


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
    return yaw_of(axis)


def door_angle(link_pts: np.ndarray, hinge: Hinge, closed_direction: float, min_radius_m: float) -> float | None:
    """Opening angle (rad): how far the panel's direction has turned from ``closed_direction``."""
    now = panel_direction(link_pts, hinge, min_radius_m)
    if now is None:
        return None
    return float(hinge.open_sign * turn_between(closed_direction, now))
