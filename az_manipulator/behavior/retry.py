"""Retry a grasp subtree with the next candidate (the 2021 drawer code retried the same one)."""
from __future__ import annotations

from typing import Callable

import py_trees
from py_trees.common import Status

from az_manipulator.behavior.blackboard import FeatureBoard

GRASP_INDEX_KEY = "grasp_index"


class RetryWithNextGrasp(py_trees.decorators.Decorator):
    """On the child's FAILURE, advance ``board[index_key]`` and run the child again.

    Gives up (FAILURE) after ``max_attempts`` failed attempts in all, or when the index runs
    past ``num_candidates()`` (if given). The index is not reset when this node restarts:
    a grasp that failed once is not tried first again.
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, board: FeatureBoard, max_attempts: int,
                 index_key: str = GRASP_INDEX_KEY, num_candidates: Callable[[], int] | None = None):
        super().__init__(name=name, child=child)
        if max_attempts < 1:
            raise ValueError(f"{name}: max_attempts must be >= 1, got {max_attempts}")
        self.board, self.max_attempts, self.index_key = board, max_attempts, index_key
        self.num_candidates = num_candidates
        self.failures = 0
        if not board.has(index_key):
            board.set(index_key, 0)

    def initialise(self) -> None:
        self.failures = 0

    def update(self) -> Status:
        status = self.decorated.status
        if status != Status.FAILURE:
            self.feedback_message = f"attempt {self.failures + 1}, grasp {self.board.get(self.index_key)}"
            return status
        self.failures += 1
        if self.failures >= self.max_attempts:
            self.feedback_message = f"gave up after {self.failures} attempts"
            return Status.FAILURE
        index = self.board.increment(self.index_key)
        if self.num_candidates is not None and index >= self.num_candidates():
            self.feedback_message = f"no grasp candidate left (index {index})"
            return Status.FAILURE
        self.feedback_message = f"attempt {self.failures} failed; next grasp {index}"
        return Status.RUNNING  # the child restarts (initialise) on the next tick
