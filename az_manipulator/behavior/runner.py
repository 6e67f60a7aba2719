"""Tick a tree once per policy step and say, in one line, where it is and what last failed."""
from __future__ import annotations

import py_trees
from py_trees.common import Status

from az_manipulator.behavior.behaviours import ConditionBehaviour


class _FailureRecorder(py_trees.visitors.VisitorBase):
    """Remembers the latest leaf that failed. Conditions are left out: a false condition is a
    branch decision in a selector, not something going wrong."""

    def __init__(self):
        super().__init__(full=False)
        self.name: str | None = None
        self.message: str | None = None

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        if behaviour.status == Status.FAILURE and not behaviour.children and not isinstance(behaviour, ConditionBehaviour):
            self.name = behaviour.name
            self.message = f"{behaviour.name}: {behaviour.feedback_message}" if behaviour.feedback_message \
                else behaviour.name


class TreeRunner:
    """Owns a :class:`py_trees.trees.BehaviourTree`; call :meth:`tick` once per policy step."""

    def __init__(self, root: py_trees.behaviour.Behaviour):
        self.tree = py_trees.trees.BehaviourTree(root)
        self._failures = _FailureRecorder()
        self.tree.visitors.append(self._failures)
        self.tree.setup(timeout=1.0)
        self.ticks = 0

    @property
    def root(self) -> py_trees.behaviour.Behaviour:
        return self.tree.root

    @property
    def status(self) -> Status:
        return self.root.status

    def tick(self) -> Status:
        self.tree.tick()
        self.ticks += 1
        return self.root.status

    @property
    def last_failure(self) -> str | None:
        """Name of the latest non-condition leaf that returned FAILURE (None if none has)."""
        return self._failures.name

    @property
    def last_failure_message(self) -> str | None:
        """``"<node>: <why>"`` for :attr:`last_failure`, e.g. ``"Pull: budget of 60 steps exhausted"``."""
        return self._failures.message

    def active_path(self) -> str:
        return active_path(self.root)

    def reset(self) -> None:
        """Stop every node (a new episode); the next tick starts from the root again."""
        self.root.stop(Status.INVALID)
        self._failures.name = self._failures.message = None
        self.ticks = 0


def root_of(tree) -> py_trees.behaviour.Behaviour:
    if isinstance(tree, TreeRunner):
        return tree.root
    if isinstance(tree, py_trees.trees.BehaviourTree):
        return tree.root
    if isinstance(tree, py_trees.behaviour.Behaviour):
        return tree
    raise TypeError(f"expected a TreeRunner, BehaviourTree or Behaviour, got {type(tree).__name__}")


def tick_once(tree) -> Status:
    """One tick of ``tree`` (a TreeRunner, BehaviourTree or bare root behaviour)."""
    if isinstance(tree, TreeRunner):
        return tree.tick()
    if isinstance(tree, py_trees.trees.BehaviourTree):
        tree.tick()
        return tree.root.status
    root = root_of(tree)
    for _ in root.tick():
        pass
    return root.status


def active_path(tree) -> str:
    """Root to the deepest node of the last tick, e.g. ``"Root > Open > Pull"``."""
    root = root_of(tree)
    node = root.tip() or root
    names = []
    while node is not None:
        names.append(node.name)
        if node is root:
            break
        node = node.parent
    return " > ".join(reversed(names))


def last_failure(tree) -> str | None:
    """The latest failing action leaf of a :class:`TreeRunner` (others keep no record)."""
    if not isinstance(tree, TreeRunner):
        raise TypeError("last_failure needs a TreeRunner, which records failures as it ticks")
    return tree.last_failure
