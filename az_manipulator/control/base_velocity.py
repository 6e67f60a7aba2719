"""Driving the mobile base by velocity through its position PID: what the dual-arm policies use
to push, carry and back off under feedback from what they see, and their own yaw gains."""
from __future__ import annotations

import copy

import numpy as np

from az_manipulator.control.settings import ControlConfig
from az_manipulator.planar import wrap_angle
from az_manipulator.robot_geometry import BASE_XY, BASE_YAW


def velocity_target(q: np.ndarray, v_W, kp_xy: float) -> np.ndarray:
    """Base x, y target that makes the translation PID (``u = kp e``, in m/s per m) drive at the
    world-frame velocity ``v_W``: the target leads the base by v / kp. Commanding velocities this
    way keeps the feedback loops (pushing, carrying) in the policy, where they can see what they push."""
    return np.asarray(q[BASE_XY], float) + np.asarray(v_W, float) / kp_xy


def yaw_target(q: np.ndarray, want: float, max_rate: float, kp_yaw: float) -> float:
    """Yaw target towards ``want`` that turns the base at most ``max_rate`` rad/s: turning a base
    whose hands are on an object sweeps the hands sideways, so the rate is a contact force."""
    err = wrap_angle(want - q[BASE_YAW])
    lead = max_rate / kp_yaw
    return float(q[BASE_YAW] + np.clip(err, -lead, lead))


def speed_towards(distance: float, max_speed: float, gain: float, min_speed: float = 0.0) -> float:
    """A speed that slows down linearly into a goal: min(max, gain * distance) (not below min)."""
    return float(np.clip(gain * distance, min_speed, max_speed))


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
