"""The challenge entry point: ``UserPolicy(env_name)`` with ``obs_mode``, ``reset()`` and
``act(obs)``, as the 2021 evaluator expected. It hands each task to the project's policy for
it, named in :data:`TASK_POLICIES` (``module:Class``, built as ``Class(env_name, config=...)``).
Sim-free: nothing here imports the simulator.
"""
from __future__ import annotations

import importlib

import numpy as np

# The project's policy for each task (``--config paper|default`` picks the variant).
TASK_POLICIES = {
    "OpenCabinetDrawer-v0": "az_manipulator.policies.cabinet:OpenCabinetDrawerPolicy",
    "OpenCabinetDoor-v0": "az_manipulator.policies.cabinet:OpenCabinetDoorPolicy",
    "PushChair-v0": "az_manipulator.policies.chair.policy:PushChairPolicy",
    "MoveBucket-v0": "az_manipulator.policies.bucket.policy:MoveBucketPolicy",
}


def _load(path: str):
    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


class UserPolicy:
    obs_mode = "pointcloud"

    def __init__(self, env_name: str, config: str | None = None):
        name = env_name.split(":")[-1]
        if name not in TASK_POLICIES:
            raise ValueError(f"no policy for env {env_name!r}; known: {', '.join(TASK_POLICIES)}")
        self.env_name = name
        self.config = config
        self._impl = _load(TASK_POLICIES[name])(name, config=config)

    def reset(self) -> None:
        reset = getattr(self._impl, "reset", None)
        if callable(reset):
            reset()

    def act(self, obs) -> np.ndarray:
        return np.asarray(self._impl.act(obs), dtype=np.float32)

    # What the evaluator reports: is this a stand-in, and what was the policy doing.
    @property
    def is_placeholder(self) -> bool:
        return bool(getattr(self._impl, "is_placeholder", False))

    @property
    def behavior_state(self):
        return getattr(self._impl, "behavior_state", None)

    @property
    def failure_reason(self):
        return getattr(self._impl, "failure_reason", None)
