"""Joint-target tracking for the oracle: proportional velocities, scaled as one vector.

Per-joint clipping would bend the path (the arm arrives long before the base); scaling the whole
velocity vector by one factor keeps the motion on the straight line in joint space, so the
gripper sweeps the path the planner expects.
"""
from __future__ import annotations

import numpy as np

from az_manipulator.control.action import velocities_to_action, velocity_ranges
from az_manipulator.control.settings import ActionRanges
from az_manipulator.planar import wrap_angle
from az_manipulator.robot_geometry import BASE_XY, BASE_YAW, FINGERS, HEIGHT
from az_manipulator.sim import contract as C

ARMS = "single"
N_JOINTS = 13
FINGER_IDX = FINGERS["right"]  # the single arm's two finger entries
FINGER_MID = (C.FINGER_POS_RANGE[0] + C.FINGER_POS_RANGE[1]) / 2
FINGER_HALF_RANGE = (C.FINGER_POS_RANGE[1] - C.FINGER_POS_RANGE[0]) / 2


def gain_vector(base: float, yaw: float, height: float, arm: float) -> np.ndarray:
    """One gain per action entry (0 at the fingers, which take position targets)."""
    k = np.full(N_JOINTS, arm)
    k[BASE_XY], k[BASE_YAW], k[HEIGHT] = base, yaw, height
    k[FINGER_IDX] = 0.0
    return k


def finger_action(opening_m: float | None) -> float:
    """Action of one finger for a position target in metres; None closes (-1, squeezing)."""
    if opening_m is None:
        return -1.0
    return float(np.clip((opening_m - FINGER_MID) / FINGER_HALF_RANGE, -1.0, 1.0))


class CoordinatedTracker:
    """``velocity = kp e (+ ki integral(e))`` with ``e = q_target - q``, uniformly scaled into the
    velocity limits.

    The integral makes up for the velocity drives giving way under load (an arm joint's drive
    has damping 100: a 10 N m load from a door's damping costs it 0.1 rad/s). It integrates only
    while the command is not saturated and is capped at ``integral_share`` of each joint's
    velocity limit, so large moves cannot wind it up; :meth:`reset` clears it for a new target.
    """

    def __init__(self, kp: np.ndarray, ki: np.ndarray, ranges: ActionRanges, speed_fraction: float,
                 integral_share: float):
        self.kp = np.asarray(kp, float)
        self.ki = np.asarray(ki, float)
        self.ranges = ranges
        self.vmax = velocity_ranges(ARMS, ranges) * speed_fraction  # NaN at the fingers
        self._moving = ~np.isnan(self.vmax)
        self._i_cap = np.where(self._moving & (self.ki > 0), integral_share * np.nan_to_num(self.vmax), 0.0)
        self.integral = np.zeros(N_JOINTS)  # ki * integral(e), in velocity units

    def reset(self) -> None:
        self.integral[:] = 0.0

    def velocities(self, q: np.ndarray, q_target: np.ndarray, integrate: bool = False) -> np.ndarray:
        e = np.asarray(q_target, float) - np.asarray(q, float)
        e[BASE_YAW] = wrap_angle(e[BASE_YAW])
        e = np.where(self._moving, e, 0.0)
        limit = self.vmax[self._moving]
        p_term = self.kp * e
        if integrate and np.max(np.abs(p_term[self._moving]) / limit) <= 1.0:  # only while tracking closely
            self.integral = np.clip(self.integral + self.ki * e * C.STEP_DT, -self._i_cap, self._i_cap)
        v = p_term + self.integral
        over = np.max(np.abs(v[self._moving]) / limit)
        return v / over if over > 1.0 else v

    def action(self, q: np.ndarray, q_target: np.ndarray, finger_opening_m: float | None,
               integrate: bool = False) -> np.ndarray:
        """``integrate``: use the integral term (for tracking under load; off for free moves,
        where it would only add overshoot)."""
        v = self.velocities(q, q_target, integrate)
        a = velocities_to_action(v, float(q[BASE_YAW]), self.ranges, ARMS)
        a[FINGER_IDX] = finger_action(finger_opening_m)
        return a.astype(np.float32)

    def hold(self, finger_opening_m: float | None) -> np.ndarray:
        """Zero velocity everywhere, fingers as given."""
        self.reset()
        a = np.zeros(N_JOINTS, np.float32)
        a[FINGER_IDX] = finger_action(finger_opening_m)
        return a
