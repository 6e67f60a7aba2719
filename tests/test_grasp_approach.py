"""The approach to a grasp. The pre-grasp plan follows its grasp: planned again when it moves,
and (the default variants) when it turns past "reached" (a re-estimated handle swapping which way
the fingers close: a plan kept for the old roll was never reached and spent the pre-grasp's
budget). A door grasp whose hand strays off its straight approach line fails at once.
"""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from az_manipulator.behavior import FeatureBoard
from az_manipulator.policies.cabinet.behaviours import Q, TCP, Grasp, PreGrasp
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.episode import EPISODE_KEY, CabinetEpisode
from test_door_swing import FakeRobot

P_W = np.array([-0.3, 0.0, 0.6])
R_WG = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # approach +x, into the front


def turned(angle_rad: float) -> np.ndarray:
    """R_WG rolled about its approach axis (its z)."""
    return R_WG @ Rotation.from_rotvec([0.0, 0.0, angle_rad]).as_matrix()


def pregrasp(task="OpenCabinetDoor", variant="default"):
    cfg = CabinetPolicyConfig.load(task, variant)
    board = FeatureBoard()
    kind = "door" if task == "OpenCabinetDoor" else "drawer"
    board.update(**{EPISODE_KEY: CabinetEpisode(cfg, kind), Q: np.zeros(13), TCP: np.eye(4)})
    node = PreGrasp("PreGrasp", board, FakeRobot(), cfg)
    node.initialise()
    return node


def test_a_grasp_that_turned_past_reached_is_planned_again():
    node = pregrasp()
    assert node.cfg.motion.replan_rot_rad == pytest.approx(node.cfg.motion.reached_rot_rad)
    assert node.plan_stale(P_W, R_WG)  # no plan yet
    node.planned_for = (P_W.copy(), R_WG.copy())
    assert not node.plan_stale(P_W, R_WG)
    assert not node.plan_stale(P_W, turned(0.05))  # noise in the estimate: still reached
    assert node.plan_stale(P_W, turned(np.pi / 2))  # the fingers to close the other way
    assert node.plan_stale(P_W + [0.0, 0.01, 0.0], R_WG)  # moved more than half of "reached"


def test_the_drawer_default_replans_on_a_turn_too():
    node = pregrasp("OpenCabinetDrawer")
    node.planned_for = (P_W.copy(), R_WG.copy())
    assert node.plan_stale(P_W, turned(np.pi / 2))


def test_paper_replans_on_a_move_only():
    node = pregrasp("OpenCabinetDoor", "paper")
    assert node.cfg.motion.replan_rot_rad == 0.0
    node.planned_for = (P_W.copy(), R_WG.copy())
    assert not node.plan_stale(P_W, turned(np.pi / 2))
    assert node.plan_stale(P_W + [0.0, 0.01, 0.0], R_WG)


def test_the_command_plans_again_for_the_turned_grasp():
    node = pregrasp()
    planned = []
    node.plan_pregrasp = lambda p, R, back: planned.append(R.copy()) or np.zeros(13)
    for R in (R_WG, turned(0.02), turned(np.pi / 2), turned(np.pi / 2)):
        node.pose = (P_W, R, R[:, 2])
        assert node.command() is not None
    assert len(planned) == 2  # the first pose, then the turned one (once)
    assert np.allclose(planned[1], turned(np.pi / 2))


def grasp_with_tcp(task, offset):
    """A Grasp on P_W (approach +x) with the TCP at ``offset`` from the grasp pose."""
    cfg = CabinetPolicyConfig.load(task, "default")
    board = FeatureBoard()
    X = np.eye(4)
    X[:3, 3] = P_W + np.asarray(offset, float)
    board.update(**{EPISODE_KEY: CabinetEpisode(cfg, "door"), Q: np.zeros(13), TCP: X})
    node = Grasp("Grasp", board, FakeRobot(), cfg)
    node.pose = (P_W, R_WG, R_WG[:, 2])
    return node


def test_a_grasp_whose_hand_strays_off_its_approach_line_fails_at_once():
    on_line = grasp_with_tcp("OpenCabinetDoor", [-0.08, 0.0, 0.0])  # 8 cm back, on the line
    assert on_line.off_line_m() == pytest.approx(0.0) and on_line.failure() is None
    wobble = grasp_with_tcp("OpenCabinetDoor", [-0.05, 0.01, -0.01])  # 1.4 cm off: a base's wobble
    assert wobble.failure() is None
    dive = grasp_with_tcp("OpenCabinetDoor", [-0.05, 0.0, -0.11])  # dove 11 cm below the line
    assert dive.off_line_m() == pytest.approx(0.11)
    assert "left its approach line by 11.0 cm" in dive.failure()
    drawer = grasp_with_tcp("OpenCabinetDrawer", [-0.05, 0.0, -0.11])  # (off on drawers)
    assert drawer.failure() is None
