"""Reference points for the evaluator: zero action, random action, and the placeholder that
stands in for a task policy not written yet.

All take the challenge interface: ``Policy(env_name, config=None)``, ``reset()``, ``act(obs)``.
The action size comes from the task (single arm 13, dual arm 22); for an env this module does
not know, from the observation's agent vector.
"""
from __future__ import annotations

import zlib

import numpy as np

from .. import obs_format

ACTION_SIZE = {"single": len(obs_format.SINGLE_ARM_JOINTS), "dual": len(obs_format.DUAL_ARM_JOINTS)}
AGENT_SIZE_TO_ARMS = {obs_format.agent_layout(arms)["_size"].stop: arms for arms in ACTION_SIZE}


def task_of(env_name: str) -> str:
    """``OpenCabinetDrawer-v0`` -> ``OpenCabinetDrawer``."""
    return env_name.split(":")[-1].rsplit("-v", 1)[0]


def action_size(env_name: str, obs=None) -> int:
    arms = obs_format.TASK_ARMS.get(task_of(env_name))
    if arms is None and obs is not None:
        arms = AGENT_SIZE_TO_ARMS.get(len(obs["agent"]))
    if arms is None:
        raise ValueError(f"cannot tell the action size of {env_name!r}")
    return ACTION_SIZE[arms]


class ZeroPolicy:
    """Holds every joint still (velocity targets 0, fingers at their start opening)."""

    obs_mode = "pointcloud"
    is_placeholder = False

    def __init__(self, env_name: str, config: str | None = None):
        self.env_name = env_name
        self.behavior_state = "idle"
        self.failure_reason = None

    def reset(self) -> None:
        pass

    def act(self, obs) -> np.ndarray:
        return np.zeros(action_size(self.env_name, obs), dtype=np.float32)


class RandomPolicy:
    """Uniform actions in [-1, 1]. Seeded per episode from the first observation, which the
    level decides: the same level gives the same actions, whichever worker runs it."""

    obs_mode = "pointcloud"
    is_placeholder = False

    def __init__(self, env_name: str, config: str | None = None, seed: int = 0):
        self.env_name = env_name
        self.seed = seed
        self.behavior_state = "random"
        self.failure_reason = None
        self._rng = None

    def reset(self) -> None:
        self._rng = None

    def act(self, obs) -> np.ndarray:
        if self._rng is None:
            agent = np.ascontiguousarray(obs["agent"], dtype=np.float32)
            self._rng = np.random.default_rng([self.seed, zlib.crc32(agent.tobytes())])
        n = action_size(self.env_name, obs)
        return self._rng.uniform(-1.0, 1.0, n).astype(np.float32)


class PlaceholderZeroPolicy(ZeroPolicy):
    """Stands in for a task policy that does not exist yet. Its results are not ours: the
    evaluator labels them PLACEHOLDER."""

    is_placeholder = True

    def __init__(self, env_name: str, config: str | None = None):
        super().__init__(env_name, config)
        self.behavior_state = "placeholder"
        self.failure_reason = "placeholder policy (task policy not written yet)"
