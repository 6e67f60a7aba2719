"""MoveBucket oracle: the MoveBucket policy's own tree, motions and rim perception, run on a
perfect cloud: samples of the bucket's collision surfaces (body, rim and handle) at their current
poses, read from the simulator, instead of the cameras' partial, occluded view. It shows the task
can be solved through the normal action and, against the policy, what the camera view costs.
"""
from __future__ import annotations

import numpy as np

from az_manipulator.policies.bucket.policy import MoveBucketPolicy

from .surface import PerfectViewOracle


class BucketOracle(PerfectViewOracle, MoveBucketPolicy):
    """``BucketOracle("MoveBucket-v0", config="default")``; the evaluator calls
    ``bind_env(env.unwrapped)`` after each reset. State-only observations are enough."""

    OBJECT_ATTR = "bucket"

    def __init__(self, env_name: str = "MoveBucket-v0", config=None):
        super().__init__(env_name, config)

    def object_cloud(self, obs: dict, q: np.ndarray) -> np.ndarray:
        points = self.object_surface()
        p = self.cfg.perception
        return points[(points[:, 2] > p.min_z_m) & (points[:, 2] < p.max_z_m)]  # the policy's height cut
