"""What a motion leaf publishes: a :class:`MotionCommand` on the board's ``command`` key.

A leaf does not move the robot itself: the policy turns the command into IK targets and an
action (:mod:`az_manipulator.policies.base`). The leaves are classes on
:mod:`az_manipulator.behavior.behaviours`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

COMMAND_KEY = "command"
NEVER = 10**9  # budget of a leaf that only a condition ends (holding still until the episode ends)


@dataclass(frozen=True, eq=False)  # eq=False: a numpy field makes == ambiguous
class MotionCommand:
    """What the arm(s) and base should do this step.

    ``gripper_targets``: opaque target objects for the IK (the policy's ``GripperTarget``s);
    ``joint_target``: an action-order joint vector instead of gripper targets;
    ``fingers``: side -> "open" | "close"; ``options``: extras for the planner (e.g. which
    joints may move); ``source``: the node that issued it, for logs.
    """
    source: str
    gripper_targets: tuple = ()
    joint_target: np.ndarray | None = None
    fingers: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)
