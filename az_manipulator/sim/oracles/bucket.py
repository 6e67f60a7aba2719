"""MoveBucket oracle: the MoveBucket policy's own tree, motions and rim perception, run on a
perfect cloud: samples of the bucket's collision surfaces (body, rim and handle) at their current
poses, read from the simulator, instead of the cameras' partial, occluded view. It shows the task
can be solved through the normal action and, against the policy, what the camera view costs.
"""
from __future__ import annotations

import numpy as np

from az_manipulator.policies.move_bucket import MoveBucketPolicy

from .surface import SurfaceSampler


class BucketOracle(MoveBucketPolicy):
    """``BucketOracle("MoveBucket-v0", config="default")``; the evaluator calls
    ``bind_env(env.unwrapped)`` after each reset. State-only observations are enough."""

    requires_privileged_env = True
    obs_mode = "agent"
    is_placeholder = False

    def __init__(self, env_name: str = "MoveBucket-v0", config=None):
        self.env = None
        self.sampler: SurfaceSampler | None = None
        super().__init__(env_name, config)

    def bind_env(self, env) -> None:
        self.env = getattr(env, "unwrapped", env)
        self.sampler = SurfaceSampler(self.env.bucket)  # the bucket may be a new model each episode

    def reset(self) -> None:
        super().reset()
        self._checked = True  # an "agent" observation: no cloud to check

    def object_cloud(self, obs: dict, q: np.ndarray) -> np.ndarray:
        if self.env is None or self.sampler is None:
            raise RuntimeError("BucketOracle needs bind_env(env.unwrapped) before act()")
        points = self.sampler.world()
        p = self.cfg.perception
        return points[(points[:, 2] > p.min_z_m) & (points[:, 2] < p.max_z_m)]  # the policy's height cut
