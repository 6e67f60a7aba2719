"""The pre-grasp plan follows its grasp: planned again when the grasp moves, and (the default
variants) when it turns past "reached", e.g. a re-estimated handle swapping which way the fingers close.
A plan kept for the old roll was never reached and spent the pre-grasp's budget."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from az_manipulator.behavior import FeatureBoard
from az_manipulator.policies.cabinet.behaviours import Q, TCP, PreGrasp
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
