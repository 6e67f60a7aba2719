"""The mobile Panda's joint vector, named: slices into the action-order joint vector built from
:mod:`az_manipulator.obs_format`, its start pose and the height actuator's range. Sim-free.

Action order (single arm, 13): base x, base y, base yaw, height, right arm joints 1-7, right
fingers 1-2; the dual arm appends the left arm's 7 joints and 2 fingers (22).
"""
from __future__ import annotations

import numpy as np

from az_manipulator.obs_format import ARM_JOINTS, BASE_JOINTS, DUAL_ARM_JOINTS, SINGLE_ARM_JOINTS

SIDES = ("right", "left")
START_ARM_QPOS = (0.0, 0.0, 0.0, -1.5, 0.0, 3.0, 0.78)  # every episode starts each arm here (docs/tasks.md)
START_FINGER_QPOS = 0.02  # each finger joint at the start: the gripper half open
HEIGHT_RANGE_M = (0.0, 1.6)  # the height actuator's travel

BASE_XY = slice(0, 2)  # base x, y in the world frame (m)
BASE_YAW = 2  # base heading (rad)
BASE_XY_YAW = slice(0, 3)
HEIGHT = 3  # the height actuator (m)
BASE_AND_HEIGHT = slice(0, len(BASE_JOINTS))


def _block(names: list[str], side: str, which: slice) -> slice:
    """The slice of ``names`` holding ``ARM_JOINTS[side][which]`` (they are contiguous)."""
    first = names.index(ARM_JOINTS[side][which][0])
    return slice(first, first + len(ARM_JOINTS[side][which]))


ARM = {side: _block(DUAL_ARM_JOINTS, side, slice(0, 7)) for side in SIDES}  # 7 arm joints per side
FINGERS = {side: _block(DUAL_ARM_JOINTS, side, slice(7, 9)) for side in SIDES}  # 2 finger joints per side
ARM_AND_FINGERS = {side: slice(ARM[side].start, FINGERS[side].stop) for side in SIDES}
BOTH_ARMS = slice(ARM["right"].start, FINGERS["left"].stop)  # dual arm: both arms with fingers
assert SINGLE_ARM_JOINTS == DUAL_ARM_JOINTS[:FINGERS["right"].stop]  # single arm = the dual's prefix


def finger_width(q: np.ndarray, side: str = "right") -> float:
    """Opening between the two fingers (m): the sum of their joint positions."""
    return float(np.sum(q[FINGERS[side]]))


def start_qpos(arms: str, base_xy_yaw=(0.0, 0.0, 0.0), height_m: float = 0.0) -> np.ndarray:
    """Action-order joint vector of the start pose with the base and height given."""
    names = SINGLE_ARM_JOINTS if arms == "single" else DUAL_ARM_JOINTS
    q = np.zeros(len(names))
    q[BASE_XY_YAW] = base_xy_yaw
    q[HEIGHT] = height_m
    for side in (("right",) if arms == "single" else SIDES):
        q[ARM[side]] = START_ARM_QPOS
        q[FINGERS[side]] = START_FINGER_QPOS
    return q


# The Panda hand's collision boxes in the TCP frame (TCP z = approach, y = the fingers' closing
# line), from ManiSkill's panda URDF: the TCP is 0.1034 m along the hand's z, the hand's collision
# mesh spans x +-0.0316, y -0.104..0.100, z -0.026..0.066 in the hand frame, and each finger
# (its joint at hand z 0.0584, boxes up to 0.0545 further) is ~22 mm wide (x) and ~23 mm thick (y)
# beyond its pad. (lo, hi) corners; ``FINGER_BOX_TCP`` is the +y finger at closing line 0 (shift it
# by half the opening; the other finger mirrors it in y).
HAND_BOX_TCP = ((-0.032, -0.104, -0.130), (0.032, 0.104, -0.037))
FINGER_BOX_TCP = ((-0.011, 0.0, -0.045), (0.011, 0.023, 0.010))
OPEN_FINGER_WIDTH_M = 0.08  # the pads' gap with the fingers fully open (each finger joint at 0.04)
