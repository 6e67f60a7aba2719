"""A door's pre-grasp that stalls short of its pose, on hand-built episodes (no simulator): still
for ``motion.pregrasp_stall_steps`` it plans the arm again from where the base stands (its yaw
creeps the last hundredth of a radian: the hand 2.3 cm off for 50 steps); still again, the
attempt fails then, not at the 70-step budget. A moving hand or one on its pose never stalls."""
from types import SimpleNamespace

import numpy as np
import pytest

from az_manipulator.policies.cabinet.behaviours import TCP, TCP_SPEED, PreGrasp
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.robot_geometry import BASE_XY, HEIGHT
from test_edge_grip import FakeRobot, door_cfg, episode_on_board


class FakeKinematics:
    """Answers every IK with the seed moved by +0.1 on the joints it may move; records the masks."""

    def __init__(self, success: bool = True):
        self.success, self.masks = success, []

    def joint_mask(self, base=True, yaw=True, height=True):
        mask = np.ones(13, bool)
        mask[BASE_XY], mask[2], mask[HEIGHT] = base, yaw, height
        return mask

    def solve_ik(self, seed, targets, movable):
        self.masks.append(np.asarray(movable).copy())
        q = np.asarray(seed, float) + 0.1 * np.asarray(movable)
        return SimpleNamespace(success=self.success, q=q, failure=None if self.success else "unreachable")


def pregrasp_short_of_pose(cfg, short_m: float, speed: float, kin=None):
    """A PreGrasp with a first plan made, the TCP ``short_m`` behind its pre-grasp pose."""
    board, e = episode_on_board(cfg)
    p_W, R_WG = e.handle_p.copy(), np.eye(3)  # approach along +z
    e.choose_grasp = lambda index, R_now: (p_W, R_WG, R_WG[:, 2])
    robot = FakeRobot()
    robot.kinematics = kin or FakeKinematics()
    pre = PreGrasp("PreGrasp", board, robot, cfg)
    pre.initialise()
    pre.plan, pre.planned_for = np.zeros(13), (p_W.copy(), R_WG.copy())
    X = np.eye(4)
    X[:3, 3] = p_W - R_WG[:, 2] * (pre.back_m + short_m)
    board.set(TCP, X)
    board.set(TCP_SPEED, speed)
    return pre, e, robot.kinematics


def tick(pre):
    """One tick as MotionBehaviour.update runs it: observe, done, failure, command."""
    pre.observe()
    if pre.done():
        return "done", None
    reason = pre.failure()
    if reason:
        return "failed", reason
    command = pre.command()
    pre.steps += 1
    return "running", command


def test_a_stalled_pregrasp_plans_the_arm_again_from_where_the_base_stands():
    cfg = door_cfg()
    n = cfg.motion.pregrasp_stall_steps
    assert n == 8
    pre, e, kin = pregrasp_short_of_pose(cfg, 0.023, 0.0)
    outcomes = [tick(pre) for _ in range(n)]
    assert all(status == "running" for status, _ in outcomes)
    assert pre.rebased and len(kin.masks) == 2  # grasp and pre-grasp poses, both reachable from here
    for mask in kin.masks:  # arm only: base, yaw and height stay where they are
        assert not mask[BASE_XY].any() and not mask[2] and not mask[HEIGHT]
    command = outcomes[-1][1]
    np.testing.assert_allclose(command.joint_target, pre.plan)
    np.testing.assert_allclose(e.base_plan, pre.plan)  # the Grasp keeps this base
    # Still again for as long: the attempt fails now, naming how far short it stopped.
    outcomes = [tick(pre) for _ in range(n)]
    assert [s for s, _ in outcomes[:-1]] == ["running"] * (n - 1)
    status, reason = outcomes[-1]
    assert status == "failed" and reason == "stalled 2.3 cm short of the pre-grasp pose"
    assert pre.steps < cfg.tree.pregrasp_steps


def test_no_arm_posture_from_where_the_base_stalled_fails_the_attempt():
    cfg = door_cfg()
    pre, e, _ = pregrasp_short_of_pose(cfg, 0.023, 0.0, FakeKinematics(success=False))
    outcomes = [tick(pre) for _ in range(cfg.motion.pregrasp_stall_steps)]
    assert outcomes[-1] == ("running", None)  # no command: MotionBehaviour fails the attempt
    assert e.base_plan is None


@pytest.mark.parametrize("short_m,speed", [(0.023, 0.05), (0.005, 0.0)])
def test_a_moving_hand_or_one_on_its_pose_does_not_stall(short_m, speed):
    cfg = door_cfg()
    cfg.motion.settled_speed_m_s = -1.0  # keep the one on its pose from finishing
    pre, _, kin = pregrasp_short_of_pose(cfg, short_m, speed)
    for _ in range(3 * cfg.motion.pregrasp_stall_steps):
        assert tick(pre)[0] == "running"
    assert not pre.rebased and kin.masks == []


def test_the_paper_variant_and_the_drawers_wait_for_the_budget():
    assert door_cfg("paper").motion.pregrasp_stall_steps == 0
    assert CabinetPolicyConfig.load("OpenCabinetDrawer", "default").motion.pregrasp_stall_steps == 0
