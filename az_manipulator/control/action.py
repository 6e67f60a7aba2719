"""Desired joint velocities -> the challenge's normalized action in [-1, 1].

The base x/y velocity is planned in the world frame, but the action wants it in the robot's
own frame (the base starts turned by up to +-0.05 pi; the 2021 cabinet code forgot this).
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from az_manipulator.control.settings import ActionRanges
from az_manipulator.obs_format import ARM_JOINTS, joint_names
from az_manipulator.planar import world_to_robot_xy
from az_manipulator.robot_geometry import BASE_XY, BASE_YAW, HEIGHT


class FingerCommand(enum.IntEnum):
    """Finger action: -1..1 maps onto the finger range 0..0.04 m (0 keeps the start opening), so +1 opens and -1 closes."""
    OPEN = 1
    CLOSE = -1

    @classmethod
    def parse(cls, value) -> "FingerCommand":
        """From a FingerCommand, +1 / -1, or "open" / "close" (the behavior trees' words)."""
        if isinstance(value, str):
            return cls[value.upper()]
        return cls(int(value))


@dataclass(frozen=True)
class FingerOpening:
    """Fingers held at a gap: ``width_m`` between the pads (both fingers together, 0..0.08 m), a
    hand pre-shaped to its part so that the open fingers stay off what stands beside it."""
    width_m: float

    def __post_init__(self):
        if not np.isfinite(self.width_m) or self.width_m < 0:
            raise ValueError(f"FingerOpening: width_m must be finite and >= 0, got {self.width_m}")

    def action(self, finger_m: float) -> float:
        """The finger action for this gap: each finger at width/2 on its 0..finger_m range."""
        return float(np.clip(2.0 * (self.width_m / 2.0) / finger_m - 1.0, -1.0, 1.0))


def finger_action(value, finger_m: float) -> float:
    """The action of one arm's fingers from a FingerOpening, a FingerCommand, +1 / -1, or "open" / "close"."""
    if isinstance(value, FingerOpening):
        return value.action(finger_m)
    return float(FingerCommand.parse(value))


def sides_of(arms: str) -> tuple[str, ...]:
    return ("right",) if arms == "single" else ("right", "left")


def finger_indices(arms: str) -> dict[str, list[int]]:
    names = joint_names(arms)
    return {s: [names.index(n) for n in ARM_JOINTS[s][7:]] for s in sides_of(arms)}


def velocity_ranges(arms: str, ranges: ActionRanges) -> np.ndarray:
    """Physical velocity of action +1 per action entry; NaN at the fingers (not velocities)."""
    names = joint_names(arms)
    out = np.full(len(names), ranges.arm_rad_s)
    out[BASE_XY], out[BASE_YAW], out[HEIGHT] = ranges.base_xy_m_s, ranges.base_yaw_rad_s, ranges.height_m_s
    for idx in finger_indices(arms).values():
        out[idx] = np.nan
    return out


def velocities_to_action(qdot_world: np.ndarray, base_yaw: float, ranges: ActionRanges, arms: str,
                         fingers: dict[str, FingerCommand | FingerOpening] | None = None) -> np.ndarray:
    """Normalized, clipped action from desired velocities in action order (base x/y in the world frame).

    ``fingers``: per arm side OPEN or CLOSE (or "open" / "close") or a FingerOpening; sides left out open (the fingers' entries of
    ``qdot_world`` are ignored).
    """
    qdot = np.asarray(qdot_world, float).copy()
    names = joint_names(arms)
    if qdot.shape != (len(names),):
        raise ValueError(f"qdot_world must have shape ({len(names)},), got {qdot.shape}")
    qdot[BASE_XY] = world_to_robot_xy(qdot[BASE_XY], base_yaw)
    scale = velocity_ranges(arms, ranges)
    action = np.zeros(len(names))
    moving = ~np.isnan(scale)
    action[moving] = qdot[moving] / scale[moving]
    fingers = fingers or {}
    for side, idx in finger_indices(arms).items():
        action[idx] = finger_action(fingers.get(side, FingerCommand.OPEN), ranges.finger_m)
    return np.clip(action, -1.0, 1.0)
