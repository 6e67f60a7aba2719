"""Behavior-tree building blocks on small trees."""
import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from az_manipulator.behavior import (COMMAND_KEY, Condition, FeatureBoard, GripperAction, JointAction,
                                     MotionCommand, RetryWithNextGrasp, TreeRunner, Wait, active_path,
                                     render_tree, tick_once)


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
    cond = Condition("Open?", lambda: board.get("open_fraction") >= 0.9)
    assert tick_once(cond) == Status.FAILURE  # feature not yet perceived
    board.set("open_fraction", 0.95)
    assert tick_once(cond) == Status.SUCCESS


def test_sequence_and_selector(board):
    board.set("open", False)
    log = []

    def act(name):
        return JointAction(name, board, lambda: (log.append(name), np.zeros(13))[1],
                           done_fn=lambda: board.get(f"{name}_done", False), budget_steps=10)

    root = sel("Root", Condition("Open?", lambda: board.get("open")), seq("Open", act("Grasp"), act("Pull")))
    runner = TreeRunner(root)
    assert runner.tick() == Status.RUNNING and log == ["Grasp"]
    assert runner.active_path() == "Root > Open > Grasp"
    board.set("Grasp_done", True)
    runner.tick()
    assert log[-1] == "Pull" and runner.active_path() == "Root > Open > Pull"
    assert board.get(COMMAND_KEY).source == "Pull"
    board.set("open", True)  # the selector's first branch now holds: the pull is pre-empted
    assert runner.tick() == Status.SUCCESS
    assert root.children[1].status == Status.INVALID


def test_sequence_fails_when_a_child_fails(board):
    root = seq("S", Condition("yes", lambda: True), Condition("no", lambda: False), Wait("never", 1))
    assert tick_once(root) == Status.FAILURE
    assert root.children[2].status == Status.INVALID


def test_budget_exhaustion_fails(board):
    action = GripperAction("Reach", board, targets_fn=lambda: ["target"], done_fn=lambda: False, budget_steps=3)
    runner = TreeRunner(seq("Root", action))
    statuses = [runner.tick() for _ in range(4)]
    assert statuses == [Status.RUNNING] * 3 + [Status.FAILURE]
    assert runner.last_failure == "Reach"
    assert "budget of 3 steps exhausted" in runner.last_failure_message
    cmd = board.get(COMMAND_KEY)
    assert isinstance(cmd, MotionCommand) and cmd.gripper_targets == ("target",)


def test_done_on_the_last_budgeted_step_is_success(board):
    ticks = {"n": 0}

    def done():
        ticks["n"] += 1
        return ticks["n"] > 2

    action = JointAction("Move", board, lambda: np.zeros(13), done, budget_steps=2)
    assert [tick_once(action) for _ in range(3)] == [Status.RUNNING, Status.RUNNING, Status.SUCCESS]


def test_action_without_command_fails(board):
    action = GripperAction("Grasp", board, targets_fn=lambda: None, done_fn=lambda: False, budget_steps=5)
    assert tick_once(action) == Status.FAILURE
    assert "no command" in action.feedback_message


def test_retry_advances_the_grasp_index(board):
    tried = []

    def targets():
        tried.append(board.get("grasp_index"))
        return [f"grasp {board.get('grasp_index')}"]

    grasp = GripperAction("Grasp", board, targets, done_fn=lambda: board.get("grasp_index") == 2, budget_steps=2)
    retry = RetryWithNextGrasp("Retry grasps", grasp, board, max_attempts=5)
    runner = TreeRunner(seq("Root", retry))
    status = None
    for _ in range(20):
        status = runner.tick()
        if status != Status.RUNNING:
            break
    assert status == Status.SUCCESS
    assert board.get("grasp_index") == 2
    assert tried == [0, 0, 1, 1]  # each candidate had its own full budget
    assert runner.last_failure == "Grasp"


def test_retry_gives_up_after_max_attempts_or_candidates(board):
    grasp = GripperAction("Grasp", board, lambda: ["t"], done_fn=lambda: False, budget_steps=1)
    retry = RetryWithNextGrasp("Retry", grasp, board, max_attempts=3)
    statuses = [tick_once(retry) for _ in range(6)]
    assert statuses[-1] == Status.FAILURE and board.get("grasp_index") == 2

    other = FeatureBoard()
    try:
        grasp2 = GripperAction("Grasp", other, lambda: ["t"], done_fn=lambda: False, budget_steps=1)
        retry2 = RetryWithNextGrasp("Retry", grasp2, other, max_attempts=10, num_candidates=lambda: 2)
        statuses = [tick_once(retry2) for _ in range(6)]
        assert Status.FAILURE in statuses and "no grasp candidate left" in retry2.feedback_message
    finally:
        other.close()


def test_active_path_of_a_fresh_and_a_finished_tree(board):
    root = seq("Root", Wait("Settle", 1))
    assert active_path(root) == "Root"
    tick_once(root)
    assert active_path(root) == "Root > Settle"


def test_runner_reset_starts_over(board):
    runner = TreeRunner(seq("Root", Wait("A", 1), Wait("B", 5)))
    for _ in range(3):
        runner.tick()
    assert runner.active_path() == "Root > B"
    runner.reset()
    runner.tick()
    assert runner.active_path() == "Root > A"


def test_render_writes_png_and_svg(tmp_path, board):
    root = sel("Root", Condition("Open?", lambda: False),
               seq("Open", RetryWithNextGrasp("Retry", GripperAction("Grasp", board, lambda: ["t"], lambda: False, 3),
                                              board, 2), Wait("Close gripper", 3)))
    tick_once(root)
    png = render_tree(root, tmp_path / "tree.png", use_dot=False)
    data = png.read_bytes()
    assert data.startswith(b"\x89PNG") and len(data) > 1000
    svg = render_tree(TreeRunner(root), tmp_path / "tree.svg", use_dot=False)
    assert "<svg" in svg.read_text()
    auto = render_tree(root, tmp_path / "auto.png")  # graphviz if present, else matplotlib
    assert auto.stat().st_size > 0
