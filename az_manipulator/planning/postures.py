"""Arm postures for hand poses given in the robot's own frame, solved once by the dual-arm IK.

Why postures: a hand pose given in the robot frame R (x forward, y left, z up from the floor) is
reached by the same arm joints wherever the base stands, because the arms ride on the base and
the height actuator. So the dual-arm IK for such a pose runs once, and every step after that the
base moves under joint targets alone: no IK on the hot path, and the arms keep the shape that was
checked (body distance, joint limits) while the base drives.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from az_manipulator.planning.ik import GripperTarget, RobotKinematics
from az_manipulator.robot_geometry import BASE_XY_YAW, BOTH_ARMS, HEIGHT


def tcp_rotation(approach, closing) -> np.ndarray:
    """TCP orientation (columns = TCP axes in the frame the vectors are given in): the approach
    axis is TCP z, the fingers close along TCP y."""
    z = np.asarray(approach, float)
    z = z / np.linalg.norm(z)
    y = np.asarray(closing, float)
    y = y - (y @ z) * z
    y = y / np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])


@dataclass(frozen=True)
class HandPose:
    """One hand in the robot frame R: TCP position ``p_R`` (x forward, y left, z above the floor)
    and the directions of its approach and closing axes."""
    position: tuple
    approach: tuple
    closing: tuple


def mirrored(right: HandPose) -> HandPose:
    """The left hand's pose mirrored from the right's across the robot's x-z plane."""
    flip = np.array([1.0, -1.0, 1.0])
    return HandPose(tuple(np.asarray(right.position) * flip), tuple(np.asarray(right.approach) * flip),
                    tuple(np.asarray(right.closing) * flip))


class PostureSolver:
    """Arm joints for hand poses in the robot frame, solved by the dual-arm IK (body-distance
    constraint included) with the base at the origin and fixed, and kept: see the module text."""

    def __init__(self, kinematics: RobotKinematics):
        self.kin = kinematics
        self._cache: dict = {}

    def solve(self, hands: dict[str, HandPose], body_height: float, pos_tol: float, rot_tol: float,
              seed: np.ndarray | None = None) -> np.ndarray | None:
        """Both arms' joints (the ``BOTH_ARMS`` slice, fingers included) that put each named hand
        on its pose with the height actuator at ``body_height``; None when the IK cannot (then the
        posture is unusable)."""
        key = (tuple(sorted((s, h) for s, h in hands.items())), round(body_height, 4), pos_tol, rot_tol)
        if key in self._cache:
            return self._cache[key]
        q = self.kin.model.start_configuration(body_height) if seed is None else np.asarray(seed, float).copy()
        q[BASE_XY_YAW] = 0.0
        q[HEIGHT] = body_height
        targets = [GripperTarget(side, np.asarray(h.position, float), tcp_rotation(h.approach, h.closing),
                                 pos_tol, rot_tol) for side, h in hands.items()]
        movable = self.kin.joint_mask(base=False, yaw=False, height=False)
        result = self.kin.solve_ik(q, targets, movable=movable)
        arms = None if not result.success else result.q[BOTH_ARMS].copy()
        self._cache[key] = arms
        return arms
