"""Fingers pre-shaped to the part while reaching a cabinet grasp (no simulator): the action of a
finger gap, the gap a candidate gets (the handle's seen extent across the closing line plus
``grasp.preshape_margin_m`` a side, never more than fully open), the hand-fits test with it, and
the pre-grasp and grasp commands carrying it; doors and the paper variants reach fully open."""
import numpy as np
import pytest

from az_manipulator.control.action import FingerCommand, FingerOpening, finger_action, velocities_to_action
from az_manipulator.control.settings import ControlConfig
from az_manipulator.policies.cabinet.behaviours import TCP, TCP_SPEED, Grasp, PreGrasp
from az_manipulator.policies.cabinet.clearance import rank_by_clearance
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.perception import APPROACH_CLOSED, GraspCandidate, grasp_rotation
from az_manipulator.robot_geometry import OPEN_FINGER_WIDTH_M
from test_edge_grip import FakeRobot, door_cfg, episode_on_board
from test_grasp_clearance import CLEAR, Y, Z, plane
from test_pregrasp_stall import FakeKinematics

FINGER_M = ControlConfig.load().action_ranges.finger_m  # one finger's travel, 0.04 m


@pytest.mark.parametrize("width,action", [(0.08, 1.0), (0.0, -1.0), (0.04, 0.0), (0.045, 0.125), (0.2, 1.0)])
def test_a_finger_gap_maps_onto_the_finger_range(width, action):
    assert FingerOpening(width).action(FINGER_M) == pytest.approx(action)


@pytest.mark.parametrize("bad", [-0.01, float("nan"), float("inf")])
def test_a_bad_gap_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="width_m must be finite and >= 0"):
        FingerOpening(bad)


def test_the_action_carries_the_gap_beside_the_words():
    ranges = ControlConfig.load().action_ranges
    a = velocities_to_action(np.zeros(13), 0.0, ranges, "single", {"right": FingerOpening(0.045)})
    np.testing.assert_allclose(a[-2:], 0.125)
    assert finger_action("close", FINGER_M) == float(FingerCommand.CLOSE) == -1.0


def test_the_gap_is_the_part_across_the_closing_line_plus_the_margins():
    cfg = door_cfg()
    assert cfg.grasp.preshape_margin_m is None  # doors reach fully open (measured worse pre-shaped)
    margin = cfg.grasp.preshape_margin_m = CabinetPolicyConfig.load("OpenCabinetDrawer", "default").grasp.preshape_margin_m
    assert margin == 0.015
    _, e = episode_on_board(cfg, bar_width_m=0.010)  # a horizontal bar: 0.2 m along y, 10 mm in z
    assert e.finger_gap_m(Z) == pytest.approx(0.010 + 2 * margin)  # across the bar: 40 mm, not 80
    assert e.finger_gap_m(Y) == OPEN_FINGER_WIDTH_M  # along it: never wider than fully open
    assert e.finger_gap_m(np.array([1.0, 0.0, 0.0])) == OPEN_FINGER_WIDTH_M  # along neither: the wider extent
    cfg.grasp.preshape_margin_m = None
    assert e.finger_gap_m(Z) == OPEN_FINGER_WIDTH_M


def test_a_rail_above_a_bar_blocks_the_open_fingers_but_not_the_preshaped_ones():
    """drawer-train-020: a fingertip of the fully open hand struck the frame's rail 5.5 cm above
    the bar's middle. A rail 6 cm above: the open fingers (and the test's 1 cm margin) reach 7.3 cm,
    pre-shaped to 45 mm they reach 5.6 cm."""
    grasp = GraspCandidate(np.array([-0.21, 0.0, 0.37]), Z, APPROACH_CLOSED.copy(), 0.0, "vertical")
    rail = plane((-0.23, -0.19), (-0.2, 0.2), 0.37 + 0.06)
    rotation = lambda a, c: grasp_rotation(a, c, None)  # noqa: E731
    [open_hand] = rank_by_clearance([grasp], rail, CLEAR, OPEN_FINGER_WIDTH_M, rotation)
    [preshaped] = rank_by_clearance([grasp], rail, CLEAR, lambda g: 0.045, rotation)
    assert open_hand.label.startswith("blocked(")
    assert preshaped.label == "vertical"


def board_with_choice(variant: str):
    cfg = door_cfg(variant)
    if variant == "default":  # the drawers' margin on the door episode
        cfg.grasp.preshape_margin_m = CabinetPolicyConfig.load("OpenCabinetDrawer", variant).grasp.preshape_margin_m
    board, e = episode_on_board(cfg, bar_width_m=0.012)
    p_W, R_WG = e.handle_p.copy(), np.eye(3)
    e.choose_grasp = lambda index, R_now: (p_W, R_WG, R_WG[:, 2])
    e.base_plan = np.zeros(13)
    X = np.eye(4)
    X[:3, 3] = p_W - R_WG[:, 2] * 0.3
    board.set(TCP, X)
    board.set(TCP_SPEED, 1.0)
    return cfg, board


@pytest.mark.parametrize("variant,fingers", [("default", FingerOpening(0.012 + 0.03)), ("paper", "open")])
def test_the_pregrasp_and_grasp_reach_with_the_fingers_preshaped(variant, fingers):
    cfg, board = board_with_choice(variant)
    cfg.motion.grasp_arm_only = True  # a joint-target pre-grasp (the paper variant's own is IK targets)
    pre = PreGrasp("PreGrasp", board, FakeRobot(), cfg)
    pre.initialise()
    pre.plan, pre.planned_for = np.zeros(13), (pre.episode.handle_p.copy(), np.eye(3))
    pre.observe()
    command = pre.command()
    assert command.fingers["right"] == fingers
    robot = FakeRobot()
    robot.kinematics = FakeKinematics()
    grasp = Grasp("Grasp", board, robot, cfg)
    grasp.initialise()
    cfg.motion.grasp_arm_only = False  # its IK-target command (no kinematics in these tests)
    assert grasp.command().fingers["right"] == fingers


def test_the_paper_variants_reach_fully_open():
    for task in ("OpenCabinetDrawer", "OpenCabinetDoor"):
        assert CabinetPolicyConfig.load(task, "paper").grasp.preshape_margin_m is None


def test_leaving_a_failed_grasp_the_fingers_open_fully():
    """A pre-grasp run again from the grasp pose (the grasp before it failed): pre-shaped fingers
    round the bar caught it on the way out and dragged a drawer 0.36 open."""
    cfg, board = board_with_choice("default")
    cfg.motion.grasp_arm_only = True
    pre = PreGrasp("PreGrasp", board, FakeRobot(), cfg)
    pre.initialise()
    p_W = pre.episode.handle_p.copy()
    pre.plan, pre.planned_for = np.zeros(13), (p_W.copy(), np.eye(3))
    X = np.eye(4)
    X[:3, 3] = p_W - np.array([0.0, 0.0, 0.01])  # 1 cm behind the grasp pose: the fingers round the bar
    board.set(TCP, X)
    pre.observe()
    assert pre.command().fingers["right"] == "open"
    X[:3, 3] = p_W - np.array([0.0, 0.0, cfg.grasp.pregrasp_m / 2 + 0.01])  # out past half the way: pre-shaped
    board.set(TCP, X)
    pre.observe()
    assert isinstance(pre.command().fingers["right"], FingerOpening)
