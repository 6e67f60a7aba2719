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
    """A door's hinge line, as seen on the closed door: vertical (``axis="z"``, at a side edge:
    through ``x_m, y_m``) or horizontal (``axis="y"``, at the bottom or top edge: through
    ``x_m, z_m``, along the cabinet's width)."""
    x_m: float
    y_m: float
    open_sign: float  # the door turns about world +axis by open_sign * angle (left hinge, +y: -1;
    # bottom hinge: -1, its top comes towards -x; top hinge: +1)
    width_m: float  # hinge to free edge
    axis: str = "z"
    z_m: float = 0.0

    @property
    def vertical(self) -> bool:
        return self.axis == "z"

    @property
    def at_bottom(self) -> bool:
        """Hinged at its bottom edge (an oven's or a drop-front's door: gravity opens it further)."""
        return not self.vertical and self.open_sign < 0

    @property
    def at_top(self) -> bool:
        """Hinged at its top edge (a flap-up: its weight shuts it)."""
        return not self.vertical and self.open_sign > 0


@dataclass(frozen=True)
class HingeRule:
    """Which edge a door is hinged at, from where its handle sits on the closed panel: handles
    sit near the free edge. ``horizontal``: a handle in the middle of the panel's width
    (offset below ``centred_max`` of the half-width) and near its top or bottom (offset above
    ``edge_min`` of the half-height) means a hinge at the opposite horizontal edge."""
    horizontal: bool = False
    centred_max: float = 0.5
    edge_min: float = 0.6


def estimate_hinge(link_pts: np.ndarray, handle_centroid: np.ndarray, face_x_m: float,
                   panel_thickness_m: float, rule: HingeRule = HingeRule()) -> Hinge | None:
    """The hinge is on the door's outer edge farther from the handle (handles sit near the free edge)."""
    if len(link_pts) < 10:
        return None
    y_lo, y_hi = np.percentile(link_pts[:, 1], [0.5, 99.5])
    x_hinge = face_x_m + panel_thickness_m
    if rule.horizontal:
        z_lo, z_hi = np.percentile(link_pts[:, 2], [0.5, 99.5])
        across = abs(handle_centroid[1] - (y_lo + y_hi) / 2) / max((y_hi - y_lo) / 2, 1e-6)
        up = (handle_centroid[2] - (z_lo + z_hi) / 2) / max((z_hi - z_lo) / 2, 1e-6)
        if across < rule.centred_max and abs(up) > rule.edge_min:
            bottom = up > 0  # handle high: hinged at the bottom, the top comes out and down
            return Hinge(x_hinge, float((y_lo + y_hi) / 2), -1.0 if bottom else 1.0, float(z_hi - z_lo),
                         axis="y", z_m=float(z_lo if bottom else z_hi))
    left = abs(handle_centroid[1] - y_lo) < abs(handle_centroid[1] - y_hi)  # handle low-y: hinge high-y (left)
    y_hinge = float(y_hi if left else y_lo)
    return Hinge(x_hinge, y_hinge, -1.0 if left else 1.0, float(y_hi - y_lo))


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def hinge_rotation(hinge: Hinge, angle: float) -> np.ndarray:
    """3x3 rotation that carries the door (and a hand on it) from closed to ``angle`` (rad)."""
    a = hinge.open_sign * angle
    return rot_z(a) if hinge.vertical else _rot_y(a)


def _plane(hinge: Hinge, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two coordinates of ``p`` ((3,) or (N, 3)) relative to the hinge line in the plane the
    door turns in, ordered so a turn about +axis turns them counter-clockwise: (x, y) for a
    vertical hinge, (z, x) for a horizontal one."""
    p = np.asarray(p, dtype=float)
    if hinge.vertical:
        return p[..., 0] - hinge.x_m, p[..., 1] - hinge.y_m
    return p[..., 2] - hinge.z_m, p[..., 0] - hinge.x_m


def rotate_about_hinge(p: np.ndarray, hinge: Hinge, angle: float) -> np.ndarray:
    """Point(s) ``p`` ((3,) or (N, 3), world) carried by the door from closed to ``angle`` (rad)."""
    a = hinge.open_sign * angle
    c, s = np.cos(a), np.sin(a)
    out = np.array(p, dtype=float)
    du, dv = _plane(hinge, out)
    u, v = c * du - s * dv, s * du + c * dv
    if hinge.vertical:
        out[..., 0], out[..., 1] = hinge.x_m + u, hinge.y_m + v
    else:
        out[..., 2], out[..., 0] = hinge.z_m + u, hinge.x_m + v
    return out


def bearing_about_hinge(p: np.ndarray, hinge: Hinge) -> float:
    """Bearing (rad) of point ``p`` round the hinge line, in the plane the door turns in."""
    du, dv = _plane(hinge, p)
    return float(np.arctan2(dv, du))


def radius_from_hinge(p: np.ndarray, hinge: Hinge) -> float:
    du, dv = _plane(hinge, p)
    return float(np.hypot(du, dv))


def panel_direction(link_pts: np.ndarray, hinge: Hinge, min_radius_m: float) -> float | None:
    """Bearing (rad, round the hinge line) of the door panel's width direction, pointing from
    the hinge out.

    The panel's principal axis in the plane the door turns in, not the bearing of its points: a
    2 cm thick panel seen from its front when closed and from its back when wide open would shift
    a bearing by twice its thickness's angle (~10 deg at 0.25 m); its axis does not move.
    Points near the hinge are left out (the hinge edge is seen from odd angles).
    """
    if len(link_pts) < 5:
        return None
    du, dv = _plane(hinge, link_pts)
    d = np.column_stack([du, dv])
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


def push_radius_m(width_m: float, d: DoorParams) -> float:
    """Where the push presses, from the hinge: ``push_inset_m`` in from the free edge, but never
    nearer the hinge than ``push_min_radius_fraction`` of the width (a narrow door pushed at its
    middle stalled short of its goal, the stall read as its limit)."""
    return max(width_m - d.push_inset_m, d.push_min_radius_fraction * width_m)


class PushGeometry:
    """Points behind the door's free edge, in the closed door's frame, turned to the door's angle.
    A side door is pushed at its handle's height; a flap (hinged at its bottom or top edge) across
    from its handle: the hand goes beyond the free edge (below a flap-up, above a drop-front) and
    pushes the back face there."""

    def __init__(self, h: Hinge, handle_p: np.ndarray, d: DoorParams):
        """``handle_p``: the handle's centre when closed (where along the hinge to push);
        ``d``: the door's parameters."""
        self.hinge = h
        front = h.x_m - d.panel_thickness_m
        point, inward, along = self.closed_frame(h, handle_p)
        # The hand points along the panel towards the hinge, its wide side along the edge (fits the gap).
        self.side = point(front - d.push_out_m, h.width_m + d.push_out_m)
        self.out = point(h.x_m + d.push_offset_m, h.width_m + d.push_out_m)
        self.contact = point(h.x_m + d.push_offset_m, push_radius_m(h.width_m, d))
        self.R_WG_closed = grasp_rotation(inward, along, None)

    @staticmethod
    def closed_frame(h: Hinge, handle_p: np.ndarray):
        """(point(x, r): the world point at depth ``x`` and ``r`` from the hinge along the closed
        panel, level with the handle; the direction along the panel towards the hinge; the free
        edge's direction)."""
        if h.vertical:  # the free edge lies at y = hinge + open_sign * width, the handle's height kept
            def point(x: float, r: float) -> np.ndarray:
                return np.array([x, h.y_m + h.open_sign * r, float(handle_p[2])])
            return point, np.array([0.0, -h.open_sign, 0.0]), np.array([0.0, 0.0, 1.0])

        def point(x: float, r: float) -> np.ndarray:  # the free edge at z = hinge - open_sign * width
            return np.array([x, float(handle_p[1]), h.z_m - h.open_sign * r])
        return point, np.array([0.0, 0.0, h.open_sign]), np.array([0.0, 1.0, 0.0])

    def at(self, p: np.ndarray, angle: float) -> np.ndarray:
        return rotate_about_hinge(p, self.hinge, angle)

    def rotation(self, angle: float, R_WG_now: np.ndarray) -> np.ndarray:
        R = hinge_rotation(self.hinge, angle) @ self.R_WG_closed
        flipped = np.column_stack([-R[:, 0], -R[:, 1], R[:, 2]])  # the symmetric hand: nearer roll
        return flipped if np.trace(R_WG_now.T @ flipped) > np.trace(R_WG_now.T @ R) else R

    def tangent(self, angle: float) -> np.ndarray:
        """The planar direction the contact moves in as the door opens (the seed's base pry, for
        side doors)."""
        a, b = self.at(self.contact, angle), self.at(self.contact, angle + TANGENT_EPS_RAD)
        t = (b - a)[:2]
        return t / np.linalg.norm(t)


class EdgeGripGeometry(PushGeometry):
    """The open fingers either side of an ajar door's free edge, in the frame of
    :class:`PushGeometry`: ``contact`` the grasp, ``out`` its pre-grasp ``back_m`` beyond it along
    the panel. The hand points along the panel towards the hinge, its fingers closing across the
    panel's thickness. Pulled open, the panel presses on the rear finger, whose drive gives way
    only up to its joint's limit: a hook on the edge, where a pinch on a thin bar holds by
    friction alone."""

    def __init__(self, h: Hinge, handle_p: np.ndarray, d: DoorParams, back_m: float):
        self.hinge = h
        front = h.x_m - d.panel_thickness_m
        middle = front + d.panel_thickness_m / 2  # the panel's mid-plane (closed)
        point, inward, _ = self.closed_frame(h, handle_p)
        self.contact = point(middle, h.width_m - d.edge_depth_m)
        self.out = point(middle, h.width_m - d.edge_depth_m + back_m)
        self.side = point(front - d.edge_front_m, h.width_m - d.edge_depth_m + back_m)  # in front of the door first
        self.R_WG_closed = grasp_rotation(inward, np.array([1.0, 0.0, 0.0]), None)


def edge_gap_m(hinge: Hinge, angle: float) -> float:
    """How far the free edge stands out of the closed front at ``angle`` (rad)."""
    return float(hinge.width_m * np.sin(min(max(angle, 0.0), np.pi / 2)))


def gap_angle(hinge: Hinge, gap_m: float) -> float:
    """The door angle at which its free edge stands ``gap_m`` out of the closed front
    (:func:`edge_gap_m`'s inverse)."""
    return float(np.arcsin(min(gap_m / max(hinge.width_m, 1e-6), 1.0)))
