"""The Policy pipeline on synthetic observations (no simulator)."""
import numpy as np
import pytest

from az_manipulator.behavior.behaviours import MotionBehaviour
from az_manipulator.behavior.leaves import MotionCommand
from az_manipulator.obs_format import ObservationError, agent_layout
from az_manipulator.planning.ik import GripperTarget
from az_manipulator.policies.base import Policy


def fake_obs(n_points=100, k=3):
    agent = np.zeros(38, np.float32)
    lay = agent_layout("single")
    q_other = np.r_[0.5, [0, 0, 0, -1.5, 0, 3, 0.78], 0.02, 0.02]
    agent[lay["other_qpos"]] = q_other
    rng = np.random.default_rng(0)
    return {"agent": agent, "pointcloud": {"xyz": rng.normal(size=(n_points, 3)).astype(np.float32),
                                           "rgb": np.zeros((n_points, 3), np.float32),
                                           "seg": np.zeros((n_points, k), bool)}}


class Publish(MotionBehaviour):
    """Publishes ``command_fn()`` every tick (never done)."""
    READS = ("q",)

    def __init__(self, name, board, command_fn):
        super().__init__(name, board, budget_steps=50)
        self.command_fn = command_fn

    def done(self):
        return False

    def command(self):
        return self.command_fn()


class JointTargetPolicy(Policy):
    """Drives the height actuator to 0.8 m."""

    def perceive(self, obs, q):
        self.board.set("q", q)

    def build_tree(self, board):
        def command():
            q = board.get("q").copy()
            q[3] = 0.8
            return MotionCommand(source="Raise", joint_target=q, fingers={"right": "open"})
        return Publish("Raise", board, command)


class FarTargetPolicy(Policy):
    """Asks IK for a gripper target 10 m away with the base fixed: IK must fail, visibly."""

    def perceive(self, obs, q):
        self.board.set("q", q)

    def build_tree(self, board):
        mask = self.kinematics.joint_mask(base=False, yaw=False, height=False)

        def command():
            return MotionCommand(source="Reach", gripper_targets=(GripperTarget("right", np.array([10.0, 0, 1.0])),),
                                 options={"movable": mask})
        return Publish("Reach", board, command)


def test_pipeline_turns_a_joint_target_into_an_action():
    p = JointTargetPolicy("OpenCabinetDrawer-v0")
    a = p.act(fake_obs())
    assert a.shape == (13,) and a.dtype == np.float32
    assert a[3] > 0  # raise the height actuator
    assert a[11] == 1.0 and a[12] == 1.0  # fingers open
    assert np.all(np.abs(a) <= 1)
    assert all(len(p.timings[s]) == 1 for s in ("perceive", "tree", "ik", "control"))
    assert "Raise" in p.behavior_state


def test_ik_failure_is_reported_not_hidden():
    p = FarTargetPolicy("OpenCabinetDrawer-v0")
    obs = fake_obs()
    a = p.act(obs)
    assert p.failure_reason is not None and "IK failed" in p.failure_reason
    assert p.board.get("ik_result").success is False
    # with no verified target the robot holds still
    assert np.allclose(a[:11], 0, atol=1e-6)


def test_malformed_observation_raises_at_first_call():
    p = JointTargetPolicy("OpenCabinetDrawer-v0")
    with pytest.raises(ObservationError, match="pointcloud"):
        p.act({"agent": np.zeros(38, np.float32), "rgbd": {}})
    with pytest.raises(ObservationError, match="seg"):
        p.act(fake_obs(k=1))


def test_reset_clears_state():
    p = JointTargetPolicy("OpenCabinetDrawer-v0")
    p.act(fake_obs())
    p.reset()
    assert p.q_target is None and p.step_count == 0 and p.failure_reason is None
