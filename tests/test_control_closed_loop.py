"""Closed loop in the simulator: the PID controller drives the robot to random joint targets."""
import numpy as np
import pytest
import gymnasium as gym

import az_manipulator  # noqa: F401
from az_manipulator.control.joint_controller import JointController
from az_manipulator.obs_format import qpos_from_agent

pytestmark = pytest.mark.sim
MAX_STEPS_PER_TARGET = 160  # 8 s: the base yaw loop (kp 0.5) is the slow one
TOL = {"base_xy_m": 0.02, "yaw_rad": 0.03, "height_m": 0.01, "arm_rad": 0.03}


def within(q, target):
    yaw_err = (q[2] - target[2] + np.pi) % (2 * np.pi) - np.pi
    return (np.all(np.abs(q[:2] - target[:2]) < TOL["base_xy_m"]) and abs(yaw_err) < TOL["yaw_rad"]
            and abs(q[3] - target[3]) < TOL["height_m"] and np.all(np.abs(q[4:11] - target[4:11]) < TOL["arm_rad"]))


def test_pid_reaches_20_random_joint_targets():
    env = gym.make("OpenCabinetDrawer-v0", obs_mode="agent", max_episode_steps=10_000)
    ctrl = JointController("single")
    rng = np.random.default_rng(0)
    lo = np.array([-2.8, -1.7, -2.8, -3.0, -2.8, 0.0, -2.8])
    hi = np.array([2.8, 1.7, 2.8, -0.1, 2.8, 3.7, 2.8])
    steps_needed = []
    try:
        obs, _ = env.reset(seed=0)
        for _ in range(20):
            q = qpos_from_agent(obs["agent"], "single")
            target = q.copy()
            target[:2] += rng.uniform(-0.3, 0.3, 2)
            target[2] += rng.uniform(-0.5, 0.5)
            target[3] = rng.uniform(0.1, 1.0)
            target[4:11] = np.clip(q[4:11] + rng.uniform(-0.5, 0.5, 7), lo + 0.1, hi - 0.1)
            ctrl.reset()
            for step in range(1, MAX_STEPS_PER_TARGET + 1):
                action = ctrl.step(q, target)
                assert action.shape == (13,) and np.all(np.abs(action) <= 1)
                obs, *_ = env.step(action)
                q = qpos_from_agent(obs["agent"], "single")
                if within(q, target):
                    break
            assert within(q, target), (q - target)
            steps_needed.append(step)
    finally:
        env.close()
    assert max(steps_needed) <= MAX_STEPS_PER_TARGET
