"""Motion helpers the two dual-arm policies share: robot-frame geometry, base velocity targets,
arm postures solved once by dual-arm IK, and a control config with a policy's own gains.

Why postures: a hand pose given in the robot's own frame (x forward, y left, z up from the
floor) is reached by the same arm joints wherever the base stands, because the arms ride on the
base and the height actuator. So the dual-arm IK for such a pose runs once, and every step
after that the base moves under joint targets alone: no IK on the hot path, and the arms keep
the shape that was checked (body distance, joint limits) while the base drives.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from az_manipulator.control.settings import ControlConfig
from az_manipulator.planning.ik import GripperTarget, RobotKinematics

SIDES = ("right", "left")
HEIGHT_JOINT = 3
ARM_SLICE = slice(4, 22)  # both arms, fingers included, in action order
FINGERS_IN_ARM_SLICE = (7, 8, 16, 17)  # the finger joints' places within ARM_SLICE


def arm_joints_only() -> np.ndarray:
    """Mask over ARM_SLICE that leaves the fingers out: their position follows the open/close
    command, not the arm's joint target, so "posture reached" must not wait for them."""
    mask = np.ones(ARM_SLICE.stop - ARM_SLICE.start, bool)
    mask[list(FINGERS_IN_ARM_SLICE)] = False
    return mask


def wrap_angle(a: float) -> float:
    return float((a + math.pi) % (2.0 * math.pi) - math.pi)


def heading(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw), math.sin(yaw)])


def to_robot(q: np.ndarray, p_world) -> np.ndarray:
    """World xy (or xyz: z kept) -> the robot's frame at joints ``q`` (x forward, y left)."""
    p = np.asarray(p_world, float)
    c, s = math.cos(q[2]), math.sin(q[2])
    d = p[..., :2] - q[:2]
    xy = np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)
    return np.concatenate([xy, p[..., 2:]], axis=-1) if p.shape[-1] == 3 else xy


def to_world(q: np.ndarray, p_robot) -> np.ndarray:
    """The robot's frame at joints ``q`` -> world xy (or xyz)."""
    p = np.asarray(p_robot, float)
    c, s = math.cos(q[2]), math.sin(q[2])
    xy = np.stack([c * p[..., 0] - s * p[..., 1] + q[0], s * p[..., 0] + c * p[..., 1] + q[1]], axis=-1)
    return np.concatenate([xy, p[..., 2:]], axis=-1) if p.shape[-1] == 3 else xy


def tcp_rotation(approach, closing) -> np.ndarray:
    """TCP orientation (columns = TCP axes in the frame the vectors are given in): the approach
    axis is TCP z, the fingers close along TCP y."""
    z = np.asarray(approach, float)
    z = z / np.linalg.norm(z)
    y = np.asarray(closing, float)
    y = y - (y @ z) * z
    y = y / np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])


def yaw_matrix(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def control_config(kp_yaw: float | None, ki_yaw: float | None) -> ControlConfig:
    """The project's control config, with the base-rotation gains replaced where given.

    The paper's yaw gains (kp 0.5, ki 0.2) turn the base at 0.5 rad/s per radian: aligning with a
    chair 1 rad off takes seconds of a 10 s episode, and the integral overshoots afterwards."""
    cfg = copy.deepcopy(ControlConfig.load())
    if kp_yaw is not None:
        cfg.pid.base_rotation.kp = float(kp_yaw)
    if ki_yaw is not None:
        cfg.pid.base_rotation.ki = float(ki_yaw)
    return cfg


@dataclass(frozen=True)
class HandPose:
    """One hand in the robot frame: TCP position (x forward, y left, z above the floor) and the
    directions of its approach and closing axes."""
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
        """Arm joints (action-order slice 4:22) that put each named hand on its pose with the
        height actuator at ``body_height``; None when the IK cannot (then the posture is unusable)."""
        key = (tuple(sorted((s, h) for s, h in hands.items())), round(body_height, 4), pos_tol, rot_tol)
        if key in self._cache:
            return self._cache[key]
        q = self.kin.model.start_configuration(body_height) if seed is None else np.asarray(seed, float).copy()
        q[0:3] = 0.0
        q[HEIGHT_JOINT] = body_height
        targets = [GripperTarget(side, np.asarray(h.position, float), tcp_rotation(h.approach, h.closing),
                                 pos_tol, rot_tol) for side, h in hands.items()]
        movable = self.kin.joint_mask(base=False, yaw=False, height=False)
        result = self.kin.solve_ik(q, targets, movable=movable)
        arms = None if not result.success else result.q[ARM_SLICE].copy()
        self._cache[key] = arms
        return arms


def velocity_target(q: np.ndarray, v_world_xy, kp_xy: float) -> np.ndarray:
    """Base x, y target that makes the translation PID (``u = kp e``, in m/s per m) drive at
    ``v_world_xy``: the target leads the base by v / kp. Commanding velocities this way keeps the
    feedback loops (pushing, carrying) in the policy, where they can see what they push."""
    return np.asarray(q[:2], float) + np.asarray(v_world_xy, float) / kp_xy


def yaw_target(q: np.ndarray, want: float, max_rate: float, kp_yaw: float) -> float:
    """Yaw target towards ``want`` that turns the base at most ``max_rate`` rad/s: turning a base
    whose hands are on an object sweeps the hands sideways, so the rate is a contact force."""
    err = wrap_angle(want - q[2])
    lead = max_rate / kp_yaw
    return float(q[2] + np.clip(err, -lead, lead))


def speed_towards(distance: float, max_speed: float, gain: float, min_speed: float = 0.0) -> float:
    """A speed that slows down linearly into a goal: min(max, gain * distance) (not below min)."""
    return float(np.clip(gain * distance, min_speed, max_speed))
