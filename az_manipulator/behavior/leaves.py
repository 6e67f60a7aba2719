"""Leaves: conditions on perceived features, and actions that publish motion commands.

An action does not move the robot itself: it writes a :class:`MotionCommand` to the board
(``command`` key) and the policy turns that into IK targets and an action. Every action
has a step budget, so a sub-goal that never completes fails instead of eating the episode
(the 2021 code ran phases on step counters without ever checking an outcome).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import py_trees
from py_trees.common import Status

from az_manipulator.behavior.blackboard import FeatureBoard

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


class Condition(py_trees.behaviour.Behaviour):
    """SUCCESS when ``fn()`` is true, else FAILURE. A missing feature (KeyError) counts as false."""

    def __init__(self, name: str, fn: Callable[[], bool]):
        super().__init__(name=name)
        self.fn = fn

    def update(self) -> Status:
        try:
            ok = bool(self.fn())
        except KeyError as e:
            self.feedback_message = f"feature missing: {e}"
            return Status.FAILURE
        self.feedback_message = "true" if ok else "false"
        return Status.SUCCESS if ok else Status.FAILURE


class Action(py_trees.behaviour.Behaviour):
    """Publishes ``command_fn()`` each tick until ``done_fn()`` holds (SUCCESS).

    FAILURE when the budget of ``budget_steps`` ticks is spent, or when ``command_fn``
    returns None (nothing to do, e.g. no grasp candidate left). ``done_fn`` is checked before
    the budget, so a goal reached on the last allowed step still counts.
    """

    def __init__(self, name: str, board: FeatureBoard, command_fn: Callable[[], MotionCommand | None],
                 done_fn: Callable[[], bool], budget_steps: int, command_key: str = COMMAND_KEY):
        super().__init__(name=name)
        if budget_steps < 1:
            raise ValueError(f"{name}: budget_steps must be >= 1, got {budget_steps}")
        self.board, self.command_fn, self.done_fn = board, command_fn, done_fn
        self.budget_steps, self.command_key = budget_steps, command_key
        self.steps = 0

    def initialise(self) -> None:
        self.steps = 0

    def update(self) -> Status:
        if self.done_fn():
            self.feedback_message = f"done after {self.steps} steps"
            return Status.SUCCESS
        return self._command_within_budget()

    def _command_within_budget(self) -> Status:
        """The budget check and one published command (``done_fn`` already asked this tick)."""
        if self.steps >= self.budget_steps:
            self.feedback_message = f"budget of {self.budget_steps} steps exhausted"
            return Status.FAILURE
        command = self.command_fn()
        if command is None:
            self.feedback_message = "no command (nothing to aim at)"
            return Status.FAILURE
        self.steps += 1
        self.board.set(self.command_key, command)
        self.feedback_message = f"step {self.steps}/{self.budget_steps}"
        return Status.RUNNING


class GuardedAction(Action):
    """An :class:`Action` that may also fail early: ``fail_fn()`` returns why (a string) or None.

    Order each tick: done -> fail -> budget -> command, so a goal reached on a bad step still
    counts; ``done_fn`` is asked once a tick (it may keep per-tick state, e.g. whether the
    fingers moved since the last tick). ``on_start`` runs when the node (re)starts, e.g. to
    freeze the grasp or pose it works on for one attempt.
    """

    def __init__(self, name: str, board: FeatureBoard, command_fn: Callable[[], MotionCommand | None],
                 done_fn: Callable[[], bool], budget_steps: int, fail_fn: Callable[[], str | None] | None = None,
                 on_start: Callable[[], None] | None = None):
        super().__init__(name, board, command_fn, done_fn, budget_steps)
        self.fail_fn, self.on_start = fail_fn, on_start

    def initialise(self) -> None:
        super().initialise()
        if self.on_start is not None:
            self.on_start()

    def update(self) -> Status:
        if self.done_fn():
            self.feedback_message = f"done after {self.steps} steps"
            return Status.SUCCESS
        reason = self.fail_fn() if self.fail_fn is not None else None
        if reason:
            self.feedback_message = f"{reason} (after {self.steps} steps)"
            return Status.FAILURE
        return self._command_within_budget()


class Do(py_trees.behaviour.Behaviour):
    """Runs ``fn()`` once and succeeds: bookkeeping between steps of a sequence (counting an
    attempt, forgetting a handle that moved)."""

    def __init__(self, name: str, fn: Callable[[], None]):
        super().__init__(name=name)
        self.fn = fn

    def update(self) -> Status:
        self.fn()
        return Status.SUCCESS


class GripperAction(Action):
    """An action whose command is gripper targets from ``targets_fn()`` (None: FAILURE)."""

    def __init__(self, name: str, board: FeatureBoard, targets_fn: Callable[[], Any], done_fn: Callable[[], bool],
                 budget_steps: int, fingers: dict | None = None, options: dict | None = None):
        def command():
            targets = targets_fn()
            if targets is None:
                return None
            return MotionCommand(name, tuple(targets), None, dict(fingers or {}), dict(options or {}))

        super().__init__(name, board, command, done_fn, budget_steps)


class JointAction(Action):
    """An action whose command is a joint target from ``q_fn()`` (None: FAILURE)."""

    def __init__(self, name: str, board: FeatureBoard, q_fn: Callable[[], np.ndarray | None],
                 done_fn: Callable[[], bool], budget_steps: int, fingers: dict | None = None):
        def command():
            q = q_fn()
            return None if q is None else MotionCommand(name, (), np.asarray(q, float), dict(fingers or {}))

        super().__init__(name, board, command, done_fn, budget_steps)


class Wait(py_trees.behaviour.Behaviour):
    """RUNNING for ``steps`` ticks, then SUCCESS (e.g. let the fingers close); publishes nothing."""

    def __init__(self, name: str, steps: int):
        super().__init__(name=name)
        self.steps_total, self.steps = steps, 0

    def initialise(self) -> None:
        self.steps = 0

    def update(self) -> Status:
        self.steps += 1
        return Status.SUCCESS if self.steps > self.steps_total else Status.RUNNING
