"""Tree leaves the two dual-arm policies (PushChair, MoveBucket) share, on top of
:mod:`az_manipulator.behavior`.

:class:`Step` is an :class:`~az_manipulator.behavior.leaves.Action` that can also fail early
for a named reason (the chair tilts, the bucket slipped out of the hands) and run a hook when it
(re)starts, so a leaf can freeze what it works on (the pose it backs off from, the grasp it
aims at) for the length of one attempt.
"""
from __future__ import annotations

from typing import Callable

import py_trees
from py_trees.common import Status

from az_manipulator.behavior.blackboard import FeatureBoard
from az_manipulator.behavior.leaves import Action, MotionCommand

NEVER = 10**9  # budget of a leaf that only a condition ends (holding still until the episode ends)


class Step(Action):
    """Publishes ``command_fn()`` until ``done_fn()``; FAILURE when ``fail_fn()`` names a reason,
    the budget is spent, or there is nothing to command.

    Order each tick: done, fail, budget, command: a goal reached on a bad step still counts.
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
        return super().update()


class Do(py_trees.behaviour.Behaviour):
    """Runs ``fn()`` once and succeeds: bookkeeping between steps of a sequence."""

    def __init__(self, name: str, fn: Callable[[], None]):
        super().__init__(name=name)
        self.fn = fn

    def update(self) -> Status:
        self.fn()
        return Status.SUCCESS
