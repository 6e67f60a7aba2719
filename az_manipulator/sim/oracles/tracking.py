"""Joint-target tracking for the oracle: proportional velocities, scaled as one vector.

Per-joint clipping would bend the path (the arm arrives long before the base); scaling the whole
velocity vector by one factor keeps the motion on the straight line in joint space, so the
gripper sweeps the path the planner expects.
"""
from __future__ import annotations

import numpy as np

from az_manipulator.control.action import velocities_to_action, velocity_ranges, wrap_angle
from az_manipulator.control.settings import ActionRanges
from az_manipulator.sim import contract as C

ARMS = "single"
N_JOINTS = 13
FINGER_IDX = (11, 12)
FINGER_MID = (C.FINGER_POS_RANGE[0] + C.FINGER_POS_RANGE[1]) / 2
FINGER_HALF_RANGE = (C.FINGER_POS_RANGE[1] - C.FINGER_POS_RANGE[0]) / 2


def gain_vector(kp_base: float, kp_yaw: float, kp_height: float, kp_arm: float) -> np.ndarray:
    kp = np.full(N_JOINTS, kp_arm)
    kp[0:2], kp[2], kp[3] = kp_base, kp_yaw, kp_height
    kp[list(FINGER_IDX)] = 0.0
    return kp


def finger_action(opening_m: float | None) -> float:
    """Action of one finger for a position target in metres; None closes (-1, squeezing)."""
    if opening_m is None:
        return -1.0
    return float(np.clip((opening_m - FINGER_MID) / FINGER_HALF_RANGE, -1.0, 1.0))


class CoordinatedTracker:
    """``action = P(q_target - q)``, uniformly scaled into the velocity limits."""

    def __init__(self, kp: np.ndarray, ranges: ActionRanges, speed_fraction: float):
        self.kp = np.asarray(kp, float)
        self.ranges = ranges
        self.vmax = velocity_ranges(ARMS, ranges) * speed_fraction  # NaN at the fingers
        self._moving = ~np.isnan(self.vmax)

    def velocities(self, q: np.ndarray, q_target: np.ndarray, speed_scale: float = 1.0) -> np.ndarray:
        e = np.asarray(q_target, float) - np.asarray(q, float)
        e[2] = wrap_angle(e[2])
        v = np.where(self._moving, self.kp * e, 0.0)
        limit = self.vmax[self._moving] * speed_scale
        over = np.max(np.abs(v[self._moving]) / limit)
        return v / over if over > 1.0 else v

    def action(self, q: np.ndarray, q_target: np.ndarray, finger_opening_m: float | None,
               speed_scale: float = 1.0) -> np.ndarray:
        v = self.velocities(q, q_target, speed_scale)
        a = velocities_to_action(v, float(q[2]), self.ranges, ARMS)
        a[list(FINGER_IDX)] = finger_action(finger_opening_m)
        return a.astype(np.float32)

    def hold(self, finger_opening_m: float | None) -> np.ndarray:
        """Zero velocity everywhere, fingers as given."""
        a = np.zeros(N_JOINTS, np.float32)
        a[list(FINGER_IDX)] = finger_action(finger_opening_m)
        return a
