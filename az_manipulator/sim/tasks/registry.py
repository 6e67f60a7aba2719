"""Gymnasium registration of the challenge tasks (the 2021 names, ``-v0``; ManiSkill3's own
cabinet envs are ``-v1`` and do not clash). A plain ``gym.make("OpenCabinetDrawer-v0")`` gives
the challenge observation as numpy arrays and plain-Python ``info``."""
from __future__ import annotations

import importlib

import gymnasium as gym
import numpy as np
import torch

from ..robots import mobile_panda  # noqa: F401  (registers the agents with ManiSkill3)


class RenderDeviceError(RuntimeError):
    pass


def _plain(v):
    if isinstance(v, torch.Tensor):
        v = v.detach().cpu().numpy()
    if isinstance(v, np.ndarray):
        if v.size == 1:
            v = v.reshape(()).item()
        else:
            return v
    return v


class ChallengeWrapper(gym.Wrapper):
    """numpy in, numpy out; ``info`` holds plain Python values."""

    def __init__(self, env):
        super().__init__(env)
        self.observation_space = env.single_observation_space
        self.action_space = env.single_action_space

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        return obs, self._info(info)

    def step(self, action):
        action = np.asarray(action, dtype=np.float32)
        if action.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action contains NaN or infinite values: {action}")
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, float(_plain(reward)), bool(_plain(terminated)), bool(_plain(truncated)), self._info(info)

    def render(self):
        """The frame of ``render_mode`` as numpy: (H, W, 3) uint8 for one env."""
        frame = _plain(self.env.render())
        if isinstance(frame, np.ndarray) and frame.ndim == 4 and frame.shape[0] == 1:
            frame = frame[0]
        return frame

    def _info(self, info):
        out = {k: _plain(v) for k, v in info.items()}
        base = self.env.unwrapped
        out.update(level=base.level, model_id=getattr(base, "model_id", None),
                   target_index=getattr(base, "target_index", None))
        return out


def _load_class(path: str):
    mod, name = path.split(":")
    return getattr(importlib.import_module(mod), name)


def make_challenge_env(env_class: str, **kwargs):
    cls = _load_class(env_class)
    if kwargs.get("render_mode") is not None and kwargs.get("render") is None:
        kwargs["render"] = True  # a render mode needs the renderer, state-only obs mode or not
    try:
        env = cls(**kwargs)
    except RuntimeError as err:
        text = str(err).lower()
        if any(w in text for w in ("vulkan", "render", "device")):
            raise RenderDeviceError(
                f"SAPIEN could not create a render device ({err}). The point-cloud observation needs Vulkan; "
                "run `az-manipulator doctor` to see what to install.") from err
        raise
    return ChallengeWrapper(env)
