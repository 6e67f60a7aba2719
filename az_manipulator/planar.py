"""Planar geometry both sides use: angles, yaw rotations, and the robot's frame on the floor.

Frames follow Drake's monogram habit: ``p_W`` is a point in the world frame, ``p_R`` the same
point in the robot's frame R (origin at the base's x, y; x forward, y left; z kept as the
height above the floor), ``R_WB`` a rotation taking B-frame vectors into W.
"""
from __future__ import annotations

import math

import numpy as np


def wrap_angle(a):
    """Angle(s) wrapped to [-pi, pi): a float for a scalar, an array for an array."""
    if np.ndim(a) == 0:
        return float((float(a) + math.pi) % (2.0 * math.pi) - math.pi)
    return (np.asarray(a, float) + math.pi) % (2.0 * math.pi) - math.pi


def turn_between(from_rad: float, to_rad: float) -> float:
    """The signed turn (rad, in (-pi, pi]) from bearing ``from_rad`` to bearing ``to_rad``: the
    angle of the unit vector at their difference, so no rounding of a modulo by 2 pi creeps in
    (the cabinet policies measure door angles with it; :func:`wrap_angle` may differ by an ulp)."""
    d = to_rad - from_rad
    return float(np.arctan2(np.sin(d), np.cos(d)))


def yaw_of(v) -> float:
    """Bearing (rad) of a planar vector ``v`` (its x, y)."""
    return float(np.arctan2(v[1], v[0]))


def heading(yaw: float) -> np.ndarray:
    """Unit planar vector pointing along ``yaw``."""
    return np.array([math.cos(yaw), math.sin(yaw)])


def rot_z(yaw: float) -> np.ndarray:
    """3x3 rotation by ``yaw`` about the z axis (``R_WB`` of a frame B turned by ``yaw``)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_quat_wxyz(yaw: float) -> list[float]:
    """Quaternion (w, x, y, z) of a turn by ``yaw`` about the z axis."""
    return [float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2))]


def world_to_robot_xy(v_W, base_yaw: float) -> np.ndarray:
    """A planar vector (velocity, offset) in the world frame -> in the frame of a base turned by
    ``base_yaw`` (a rotation only, no translation)."""
    c, s = math.cos(base_yaw), math.sin(base_yaw)
    vx, vy = np.asarray(v_W, float)
    return np.array([c * vx + s * vy, -s * vx + c * vy])


def to_robot(q: np.ndarray, p_W) -> np.ndarray:
    """World xy (or xyz: z kept) -> the robot's frame R at joints ``q`` (x forward, y left)."""
    p = np.asarray(p_W, float)
    c, s = math.cos(q[2]), math.sin(q[2])
    d = p[..., :2] - q[:2]
    xy = np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)
    return np.concatenate([xy, p[..., 2:]], axis=-1) if p.shape[-1] == 3 else xy


def to_world(q: np.ndarray, p_R) -> np.ndarray:
    """The robot's frame R at joints ``q`` -> world xy (or xyz: z kept)."""
    p = np.asarray(p_R, float)
    c, s = math.cos(q[2]), math.sin(q[2])
    xy = np.stack([c * p[..., 0] - s * p[..., 1] + q[0], s * p[..., 0] + c * p[..., 1] + q[1]], axis=-1)
    return np.concatenate([xy, p[..., 2:]], axis=-1) if p.shape[-1] == 3 else xy
