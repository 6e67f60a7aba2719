"""How far the target has opened, from its points in the challenge cloud: a drawer's front
(its travel is along -x), a door's hinge line and the panel's turn about it. The door is seen on
its closed front once (hinge, closed direction); every step after measures its angle from the
panel's principal axis. :class:`PushGeometry`: where behind an ajar door's free edge the hand
goes to push it.

Pure numpy, world frame (``p_W``), metres and radians.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from az_manipulator.planar import rot_z, turn_between, yaw_of
from az_manipulator.policies.cabinet.config import DoorParams
from az_manipulator.policies.cabinet.perception import grasp_rotation

TANGENT_EPS_RAD = 1e-3  # step of the numerical tangent of a door arc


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


class PushGeometry:
    """Points behind the door's free edge, in the closed door's frame, turned to the door's angle."""

    def __init__(self, h: Hinge, z: float, d: DoorParams):
        """``z``: the height to push at (the handle's when closed); ``d``: the door's parameters."""
        self.hinge, self.sign = h, h.open_sign  # the free edge lies at y = hinge + open_sign * width
        free = lambda r: h.y_m + h.open_sign * r  # noqa: E731
        front = h.x_m - d.panel_thickness_m
        self.side = np.array([front - d.push_out_m, free(h.width_m + d.push_out_m), z])
        self.out = np.array([h.x_m + d.push_offset_m, free(h.width_m + d.push_out_m), z])
        self.contact = np.array([h.x_m + d.push_offset_m, free(h.width_m - d.push_inset_m), z])
        # The hand points along the panel towards the hinge, its wide side upright (fits the gap).
        inward = np.array([0.0, -h.open_sign, 0.0])
        self.R_WG_closed = grasp_rotation(inward, np.array([0.0, 0.0, 1.0]), None)

    def at(self, p: np.ndarray, angle: float) -> np.ndarray:
        return rotate_about_hinge(p, self.hinge, angle)

    def rotation(self, angle: float, R_WG_now: np.ndarray) -> np.ndarray:
        R = rot_z(self.sign * angle) @ self.R_WG_closed
        flipped = np.column_stack([-R[:, 0], -R[:, 1], R[:, 2]])  # the symmetric hand: nearer roll
        return flipped if np.trace(R_WG_now.T @ flipped) > np.trace(R_WG_now.T @ R) else R

    def tangent(self, angle: float) -> np.ndarray:
        a, b = self.at(self.contact, angle), self.at(self.contact, angle + TANGENT_EPS_RAD)
        t = (b - a)[:2]
        return t / np.linalg.norm(t)
