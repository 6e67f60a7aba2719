"""Small leaves the cabinet trees need on top of :mod:`az_manipulator.behavior`."""
from __future__ import annotations

from typing import Callable

import py_trees
from py_trees.common import Status

from az_manipulator.behavior.blackboard import FeatureBoard
from az_manipulator.behavior.leaves import Action, MotionCommand


class GuardedAction(Action):
    """An :class:`Action` that may also fail early: ``fail_fn()`` returns why (a string) or None.

    Order each tick: done -> fail -> budget -> command, so a goal reached on a bad step still
    counts. ``on_start`` runs when the node (re)starts, e.g. to freeze the grasp it works on.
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
        # Action.update's own budget and command, without asking done_fn a second time (a
        # done_fn may keep per-tick state, e.g. whether the fingers moved since the last tick).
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


class Do(py_trees.behaviour.Behaviour):
    """Runs ``fn()`` once and succeeds (bookkeeping such as forgetting a moved handle)."""

    def __init__(self, name: str, fn: Callable[[], None]):
        super().__init__(name=name)
        self.fn = fn

    def update(self) -> Status:
        self.fn()
        return Status.SUCCESS
