"""Base classes of the task behaviours (py_trees leaves).

Each leaf is a class with its own state as attributes and its blackboard keys registered per
class with their access: ``READS`` / ``WRITES`` (collected over the class hierarchy), in the
namespace of the policy's :class:`~az_manipulator.behavior.blackboard.FeatureBoard`.

- :class:`ConditionBehaviour`: ``holds()`` answers a question and changes nothing.
- :class:`MotionBehaviour`: publishes a :class:`MotionCommand` each tick until ``done()``. Each
  tick runs ``observe()`` (the one place for per-tick bookkeeping such as stall counters), then
  done -> failure -> budget -> command, so a goal reached on the last allowed step counts and
  ``done()`` / ``failure()`` stay free of side effects. Every motion has a step budget: a
  sub-goal that never completes fails instead of eating the episode (the 2021 code ran phases
  on step counters without checking an outcome).
- :class:`BookkeepingBehaviour`: does one thing to the episode state and succeeds.
"""
from __future__ import annotations

import py_trees
from py_trees.common import Access, Status

from az_manipulator.behavior.blackboard import FeatureBoard
from az_manipulator.behavior.leaves import COMMAND_KEY, MotionCommand


def _declared(cls: type, attr: str) -> tuple[str, ...]:
    keys: list[str] = []
    for klass in reversed(cls.__mro__):
        for key in vars(klass).get(attr, ()):
            if key not in keys:
                keys.append(key)
    return tuple(keys)


class BoardBehaviour(py_trees.behaviour.Behaviour):
    """A behaviour reading and writing declared keys of its policy's board."""

    READS: tuple[str, ...] = ()
    WRITES: tuple[str, ...] = ()

    def __init__(self, name: str, board: FeatureBoard):
        super().__init__(name=name)
        self.keys = self.attach_blackboard_client(name=name, namespace=board.namespace)
        writes = _declared(type(self), "WRITES")
        for key in writes:
            self.keys.register_key(key=key, access=Access.WRITE)
        for key in _declared(type(self), "READS"):
            if key not in writes:
                self.keys.register_key(key=key, access=Access.READ)

    def read(self, key: str, default=None):
        """A declared key's value, or ``default`` while nothing has been written to it."""
        return self.keys.get(key) if self.keys.exists(key) else default


class ConditionBehaviour(BoardBehaviour):
    """SUCCESS when :meth:`holds`, else FAILURE. A missing board key counts as false."""

    def holds(self) -> bool:
        raise NotImplementedError

    def update(self) -> Status:
        try:
            ok = bool(self.holds())
        except KeyError as e:
            self.feedback_message = f"feature missing: {e}"
            return Status.FAILURE
        self.feedback_message = "true" if ok else "false"
        return Status.SUCCESS if ok else Status.FAILURE


class MotionBehaviour(BoardBehaviour):
    """Publishes :meth:`command` each tick until :meth:`done`; FAILURE when :meth:`failure`
    gives a reason, the budget of ``budget_steps`` ticks is spent, or :meth:`command` returns
    None (nothing to aim at)."""

    WRITES = (COMMAND_KEY,)

    def __init__(self, name: str, board: FeatureBoard, budget_steps: int):
        super().__init__(name, board)
        if budget_steps < 1:
            raise ValueError(f"{name}: budget_steps must be >= 1, got {budget_steps}")
        self.budget_steps = budget_steps
        self.steps = 0

    # ------------------------------------------------------------------ what subclasses write
    def start(self) -> None:
        """Called when the leaf (re)starts: freeze what one attempt works on."""

    def observe(self) -> None:
        """Per-tick bookkeeping, before the checks."""

    def done(self) -> bool:
        raise NotImplementedError

    def failure(self) -> str | None:
        return None

    def command(self) -> MotionCommand | None:
        raise NotImplementedError

    # ------------------------------------------------------------------ py_trees hooks
    def initialise(self) -> None:
        self.steps = 0
        self.start()

    def update(self) -> Status:
        self.observe()
        if self.done():
            self.feedback_message = f"done after {self.steps} steps"
            return Status.SUCCESS
        reason = self.failure()
        if reason:
            self.feedback_message = f"{reason} (after {self.steps} steps)"
            return Status.FAILURE
        if self.steps >= self.budget_steps:
            self.feedback_message = f"budget of {self.budget_steps} steps exhausted"
            return Status.FAILURE
        command = self.command()
        if command is None:
            self.feedback_message = "no command (nothing to aim at)"
            return Status.FAILURE
        self.steps += 1
        self.keys.set(COMMAND_KEY, command, overwrite=True)
        self.feedback_message = f"step {self.steps}/{self.budget_steps}"
        return Status.RUNNING


class BookkeepingBehaviour(BoardBehaviour):
    """Runs :meth:`apply` once and succeeds: bookkeeping between the steps of a sequence
    (counting an attempt, forgetting a handle that moved)."""

    def apply(self) -> None:
        raise NotImplementedError

    def update(self) -> Status:
        self.apply()
        return Status.SUCCESS
