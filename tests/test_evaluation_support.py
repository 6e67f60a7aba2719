"""Fakes for the evaluator tests (no tests here): a tiny env registered as ``FakeTask-v0`` and
policies that misbehave on purpose. Workers import this module by name
(``--env test_evaluation_support:FakeTask-v0``), so it must stay importable on its own.

The fake's level decides everything: ``obs['agent'][0]`` is the level; even levels succeed
after ``3 + level % 4`` steps; odd levels run to the time limit; level 13 crashes the
"simulator" on its second step.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from gymnasium import spaces

FAKE_ID = "FakeTask-v0"
FAKE_ENV = f"test_evaluation_support:{FAKE_ID}"
FAKE_MAX_STEPS = 12
CRASH_LEVEL = 13
RESET_FAIL_LEVEL = 17  # reset() raises, as a real model that cannot serve the task does
SUPPORT = "test_evaluation_support"


@dataclass(frozen=True)
class FakeModel:
    model_id: str


class FakeTaskEnv(gym.Env):
    def __init__(self, split="train", obs_mode="pointcloud", camera_size=None, render=None):
        if split not in ("train", "test"):
            raise ValueError(f"split must be train or test, got {split!r}")
        self.split, self.obs_mode = split, obs_mode
        self.models = [FakeModel(f"fake-{split}-{i}") for i in range(3)]
        self.n_points = 3 * (camera_size[0] * camera_size[1] if camera_size else 40)
        obs = {"agent": spaces.Box(-np.inf, np.inf, (38,), np.float32)}
        if obs_mode == "pointcloud":
            obs["pointcloud"] = spaces.Dict({"xyz": spaces.Box(-np.inf, np.inf, (self.n_points, 3), np.float32)})
        self.observation_space = spaces.Dict(obs)
        self.action_space = spaces.Box(-1.0, 1.0, (13,), np.float32)
        self.level, self.t = 0, 0

    def _obs(self):
        agent = np.zeros(38, np.float32)
        agent[0], agent[1] = self.level, self.t
        obs = {"agent": agent}
        if self.obs_mode == "pointcloud":
            n = self.n_points
            obs["pointcloud"] = {"xyz": np.zeros((n, 3), np.float32), "rgb": np.zeros((n, 3), np.float32),
                                 "seg": np.zeros((n, 3), bool)}
        return obs

    def _info(self, success):
        model = self.models[self.level % len(self.models)]
        return {"elapsed_steps": self.t, "success": bool(success), "close_enough": self.t >= 2,
                "progress": self.t / FAKE_MAX_STEPS, "level": self.level, "model_id": model.model_id,
                "target_index": self.level % 2}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if int(seed) == RESET_FAIL_LEVEL:
            raise ValueError("fake model cannot serve the task")
        self.level, self.t = int(seed), 0
        return self._obs(), self._info(False)

    def step(self, action):
        action = np.asarray(action, dtype=np.float32)
        if action.shape != self.action_space.shape or not np.all(np.isfinite(action)):
            raise ValueError(f"bad action {action!r}")
        self.t += 1
        if self.level == CRASH_LEVEL and self.t == 2:
            raise RuntimeError("fake simulator crashed")
        success = self.level % 2 == 0 and self.t >= 3 + self.level % 4
        return self._obs(), float(success), success, False, self._info(success)

    def render_rgb_array(self):
        frame = np.zeros((1, 48, 64, 3), np.uint8)
        frame[..., 1] = 40 * self.t % 255
        return frame


if FAKE_ID not in gym.registry:
    gym.register(FAKE_ID, entry_point=f"{__name__}:FakeTaskEnv", max_episode_steps=FAKE_MAX_STEPS,
                 disable_env_checker=True)


def level_of(obs) -> int:
    return int(obs["agent"][0])


class AgentZeroPolicy:
    """Zero actions from the agent vector only (no cameras: fast in the real env too)."""
    obs_mode = "agent"

    def __init__(self, env_name, config=None):
        self.n = 22 if env_name in ("PushChair-v0", "MoveBucket-v0") else 13
        self.config = config
        self.steps = 0

    @property
    def behavior_state(self):
        return f"step-{self.steps}" if self.config is None else f"config={self.config}"

    def reset(self):
        self.steps = 0

    def act(self, obs):
        self.steps += 1
        return np.zeros(self.n, np.float32)


class RaiseOnStep3Policy(AgentZeroPolicy):
    """Raises on the third act() of level 1."""

    def act(self, obs):
        a = super().act(obs)
        if level_of(obs) == 1 and self.steps == 3:
            raise ZeroDivisionError("policy bug on step 3")
        return a


class NaNPolicy(AgentZeroPolicy):
    def act(self, obs):
        a = super().act(obs)
        if level_of(obs) == 1 and self.steps == 2:
            a[4] = np.nan
        return a


class WrongShapePolicy(AgentZeroPolicy):
    def act(self, obs):
        return np.zeros(12, np.float32)


class SlowPolicy(AgentZeroPolicy):
    """Far too slow on level 1 (the episode timeout must stop it)."""

    def act(self, obs):
        if level_of(obs) == 1:
            time.sleep(2.0)
        return super().act(obs)


class SlowEverywherePolicy(AgentZeroPolicy):
    """A little slow on every level: gives a test time to kill a run mid-way."""

    def act(self, obs):
        time.sleep(0.1)
        return super().act(obs)


class DieOnLevel1Policy(AgentZeroPolicy):
    """Takes its worker down with it (as a segfault in native code would)."""

    def act(self, obs):
        if level_of(obs) == 1:
            os._exit(3)
        return super().act(obs)


class FailureReasonPolicy(AgentZeroPolicy):
    failure_reason = "handle not found"


class ManiSkill2Policy:
    """ManiSkill2's BasePolicy interface."""

    def __init__(self, env_id, observation_space, action_space):
        self.env_id, self.action_space = env_id, action_space
        self.observation_space = observation_space
        self.resets = 0

    def reset(self, observations):
        assert "agent" in observations
        self.resets += 1

    def act(self, observations):
        return np.zeros(self.action_space.shape, np.float32)

    @classmethod
    def get_obs_mode(cls, env_id):
        return "agent"

    @classmethod
    def get_control_mode(cls, env_id):
        return "base_pd_joint_vel_arm_pd_joint_vel"


class ManiSkill2BadControlPolicy(ManiSkill2Policy):
    @classmethod
    def get_control_mode(cls, env_id):
        return "pd_ee_delta_pose"


class NoConfigPolicy:
    obs_mode = "agent"

    def __init__(self, env_name):
        pass

    def act(self, obs):
        return np.zeros(13, np.float32)


class ThreadEnvPolicy(AgentZeroPolicy):
    """Reports the worker's thread pinning as its behavior state."""

    @property
    def behavior_state(self):
        return ",".join(f"{k}={os.environ.get(k)}" for k in ("OMP_NUM_THREADS", "LP_NUM_THREADS", "MKL_NUM_THREADS"))


class PrivilegedPolicy(AgentZeroPolicy):
    """An oracle-style policy: the evaluator must hand it the unwrapped env after each reset."""

    requires_privileged_env = True

    def __init__(self, env_name, config=None):
        super().__init__(env_name, config)
        self.bound = []

    def bind_env(self, env):
        self.bound.append(env)
