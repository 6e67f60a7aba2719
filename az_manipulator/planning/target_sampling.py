"""Reachable gripper targets for tests and benchmarks: FK of random valid configurations."""
from __future__ import annotations

import numpy as np

from az_manipulator.planning.ik import GripperTarget, RobotKinematics
from az_manipulator.planning.robot_model import tcp_link
from az_manipulator.robot_geometry import BASE_XY, BASE_YAW, HEIGHT


def sample_configuration(kin: RobotKinematics, q_start: np.ndarray, rng: np.random.Generator,
                         base_m: float = 0.3, yaw_rad: float = 0.5, height_m: float = 0.3,
                         arm_rad: float = 0.6) -> np.ndarray:
    """A joint vector within ``+-`` the given spreads of ``q_start``, inside the joint limits."""
    m = kin.model
    q = np.asarray(q_start, float).copy()
    q[BASE_XY] += rng.uniform(-base_m, base_m, 2)
    q[BASE_YAW] += rng.uniform(-yaw_rad, yaw_rad)
    q[HEIGHT] += rng.uniform(-height_m, height_m)
    for s in kin.sides:
        idx = m.arm_joint_indices(s)
        q[idx] += rng.uniform(-arm_rad, arm_rad, len(idx))
    return np.clip(q, m.lower, m.upper)


def sample_targets(kin: RobotKinematics, q_start: np.ndarray, n: int, rng: np.random.Generator,
                   pos_tol: float = 0.005, rot_tol: float = 0.05, **spreads) -> list[list[GripperTarget]]:
    """``n`` target sets (one full-pose target per arm), each the FK of a valid random configuration:
    valid meaning every TCP keeps the configured distance from the body, with 5 cm to spare."""
    d_min = kin.config.body_distance.min_distance_m + 0.05
    out = []
    while len(out) < n:
        q = sample_configuration(kin, q_start, rng, **spreads)
        poses = kin.forward(q)
        body = kin.body_point(q)
        if any(np.linalg.norm(poses[tcp_link(s)][:3, 3] - body) < d_min for s in kin.sides):
            continue
        out.append([GripperTarget(s, poses[tcp_link(s)][:3, 3].copy(), poses[tcp_link(s)][:3, :3].copy(),
                                  pos_tol, rot_tol) for s in kin.sides])
    return out
