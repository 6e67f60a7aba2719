"""Behavior-tree building blocks on small trees."""
import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from az_manipulator.behavior import (COMMAND_KEY, FeatureBoard, MotionCommand, RetryWithNextGrasp, TreeRunner,
                                     active_path, render_tree, tick_once)
from az_manipulator.behavior.behaviours import BookkeepingBehaviour, ConditionBehaviour, MotionBehaviour


class IsOpen(ConditionBehaviour):
    """True while the board's ``open`` flag is."""
    READS = ("open",)

    def holds(self):
        return self.keys.open


class Always(ConditionBehaviour):
    def __init__(self, name, board, answer: bool):
        super().__init__(name, board)
        self.answer = answer

    def holds(self):
        return self.answer


class Move(MotionBehaviour):
    """Publishes a joint target (or gripper ``targets``) until the board's ``<name>_done`` holds."""
    READS = ("grasp_index", "done_flags")

    def __init__(self, name, board, budget_steps, targets=None, log=None, never_done=False):
        super().__init__(name, board, budget_steps)
        self.targets, self.log, self.never_done = targets, log, never_done

    def done(self):
        return not self.never_done and self.name in (self.read("done_flags") or set())

    def command(self):
        if self.log is not None:
            self.log.append((self.name, self.read("grasp_index")))
        if self.targets is not None:
            targets = self.targets() if callable(self.targets) else self.targets
            return None if targets is None else MotionCommand(self.name, tuple(targets))
        return MotionCommand(self.name, (), np.zeros(13))


class Settle(MotionBehaviour):
    """RUNNING for its whole budget, then FAILURE (a leaf that waits)."""

    def done(self):
        return False

    def command(self):
        return MotionCommand(self.name)


class Pause(MotionBehaviour):
    """RUNNING for ``ticks`` ticks, then SUCCESS."""

    def __init__(self, name, board, ticks):
        super().__init__(name, board, ticks + 1)
        self.ticks = ticks

    def done(self):
        return self.steps >= self.ticks

    def command(self):
        return MotionCommand(self.name)


class Count(BookkeepingBehaviour):
    WRITES = ("count",)

    def apply(self):
        self.keys.set("count", (self.read("count") or 0) + 1, overwrite=True)


@pytest.fixture
def board():
    b = FeatureBoard()
    yield b
    b.close()


def seq(name, *children, memory=True):
    return py_trees.composites.Sequence(name, memory=memory, children=list(children))


def sel(name, *children, memory=False):
    return py_trees.composites.Selector(name, memory=memory, children=list(children))


def test_board_set_get_default_and_namespaces(board):
    other = FeatureBoard()
    try:
        board["handle_centroid"] = np.array([1.0, 2.0, 3.0])
        assert "handle_centroid" in board and "handle_centroid" not in other
        np.testing.assert_array_equal(board.get("handle_centroid"), [1.0, 2.0, 3.0])
        assert other.get("handle_centroid", None) is None
        with pytest.raises(KeyError, match="open_fraction"):
            board.get("open_fraction")
        assert board.increment("count") == 1 and board.increment("count") == 2
        board.clear()
        assert not board.has("count")
    finally:
        other.close()


def test_condition_reads_features(board):
    cond = IsOpen("Open?", board)
    assert tick_once(cond) == Status.FAILURE  # feature not yet perceived
    assert "feature missing" in cond.feedback_message
    board.set("open", True)
    assert tick_once(cond) == Status.SUCCESS


def done(board, *names):
    board.set("done_flags", set(names))


def test_sequence_and_selector(board):
    board.set("open", False)
    done(board)
    log = []
    root = sel("Root", IsOpen("Open?", board), seq("Open", Move("Grasp", board, 10, log=log), Move("Pull", board, 10, log=log)))
    runner = TreeRunner(root)
    assert runner.tick() == Status.RUNNING and [n for n, _ in log] == ["Grasp"]
    assert runner.active_path() == "Root > Open > Grasp"
    done(board, "Grasp")
    runner.tick()
    assert log[-1][0] == "Pull" and runner.active_path() == "Root > Open > Pull"
    assert board.get(COMMAND_KEY).source == "Pull"
    board.set("open", True)  # the selector's first branch now holds: the pull is pre-empted
    assert runner.tick() == Status.SUCCESS
    assert root.children[1].status == Status.INVALID


def test_sequence_fails_when_a_child_fails(board):
    root = seq("S", Always("yes", board, True), Always("no", board, False), Settle("never", board, 1))
    assert tick_once(root) == Status.FAILURE
    assert root.children[2].status == Status.INVALID


def test_keys_are_registered_per_behaviour_with_their_access(board):
    move, count = Move("Reach", board, 3), Count("Count", board)

    def access(b):
        return {key.split("/")[-1]: ("WRITE" if key in b.keys.write else "READ") for key in b.keys.read | b.keys.write}

    assert access(move) == {"grasp_index": "READ", "done_flags": "READ", COMMAND_KEY: "WRITE"}
    assert access(count) == {"count": "WRITE"}
    assert tick_once(count) == Status.SUCCESS and tick_once(count) == Status.SUCCESS and board.get("count") == 2


def test_budget_exhaustion_fails(board):
    done(board)
    runner = TreeRunner(seq("Root", Move("Reach", board, 3, targets=["target"])))
    statuses = [runner.tick() for _ in range(4)]
    assert statuses == [Status.RUNNING] * 3 + [Status.FAILURE]
    assert runner.last_failure == "Reach"
    assert "budget of 3 steps exhausted" in runner.last_failure_message
    cmd = board.get(COMMAND_KEY)
    assert isinstance(cmd, MotionCommand) and cmd.gripper_targets == ("target",)


def test_done_on_the_last_budgeted_step_is_success(board):
    class TwoTicks(MotionBehaviour):
        def observe(self):
            self.ticks = getattr(self, "ticks", 0) + 1

        def done(self):
            return self.ticks > 2

        def command(self):
            return MotionCommand(self.name)

    action = TwoTicks("Move", board, budget_steps=2)
    assert [tick_once(action) for _ in range(3)] == [Status.RUNNING, Status.RUNNING, Status.SUCCESS]


def test_action_without_command_fails(board):
    done(board)
    action = Move("Grasp", board, 5, targets=lambda: None)
    assert tick_once(action) == Status.FAILURE
    assert "no command" in action.feedback_message


def test_retry_advances_the_grasp_index(board):
    done(board)
    log = []

    class GraspUntilTwo(Move):
        def done(self):
            return self.read("grasp_index") == 2

    grasp = GraspUntilTwo("Grasp", board, 2, targets=["t"], log=log)
    retry = RetryWithNextGrasp("Retry grasps", grasp, board, max_attempts=5)
    runner = TreeRunner(seq("Root", retry))
    status = None
    for _ in range(20):
        status = runner.tick()
        if status != Status.RUNNING:
            break
    assert status == Status.SUCCESS
    assert board.get("grasp_index") == 2
    assert [i for _, i in log] == [0, 0, 1, 1]  # each candidate had its own full budget
    assert runner.last_failure == "Grasp"


def test_retry_gives_up_after_max_attempts_or_candidates(board):
    done(board)
    retry = RetryWithNextGrasp("Retry", Move("Grasp", board, 1, targets=["t"]), board, max_attempts=3)
    statuses = [tick_once(retry) for _ in range(6)]
    assert statuses[-1] == Status.FAILURE and board.get("grasp_index") == 2

    other = FeatureBoard()
    try:
        done(other)
        retry2 = RetryWithNextGrasp("Retry", Move("Grasp", other, 1, targets=["t"]), other, max_attempts=10,
                                    num_candidates=lambda: 2)
        statuses = [tick_once(retry2) for _ in range(6)]
        assert Status.FAILURE in statuses and "no grasp candidate left" in retry2.feedback_message
    finally:
        other.close()


def test_active_path_of_a_fresh_and_a_finished_tree(board):
    root = seq("Root", Pause("Settle", board, 1))
    assert active_path(root) == "Root"
    tick_once(root)
    assert active_path(root) == "Root > Settle"


def test_runner_reset_starts_over(board):
    runner = TreeRunner(seq("Root", Pause("A", board, 1), Pause("B", board, 5)))
    for _ in range(3):
        runner.tick()
    assert runner.active_path() == "Root > B"
    runner.reset()
    runner.tick()
    assert runner.active_path() == "Root > A"


def test_render_writes_png_and_svg(tmp_path, board):
    done(board)
    root = sel("Root", Always("Open?", board, False),
               seq("Open", RetryWithNextGrasp("Retry", Move("Grasp", board, 3, targets=["t"]), board, 2),
                   Settle("Close gripper", board, 3)))
    tick_once(root)
    png = render_tree(root, tmp_path / "tree.png", use_dot=False)
    data = png.read_bytes()
    assert data.startswith(b"\x89PNG") and len(data) > 1000
    svg = render_tree(TreeRunner(root), tmp_path / "tree.svg", use_dot=False)
    assert "<svg" in svg.read_text()
    auto = render_tree(root, tmp_path / "auto.png")  # graphviz if present, else matplotlib
    assert auto.stat().st_size > 0
