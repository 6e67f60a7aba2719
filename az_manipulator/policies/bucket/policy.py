"""MoveBucket: take the bucket with both arms (rim grasp or hug), lift it, carry it onto the
platform upright, set it down, let go, back off.

    point cloud -> rim estimate (+ lip underside, handle clutter) -> belief
      -> tree -> dual-arm IK once per hold (pre-pose, hold pose) -> joint targets -> PID

The tree is in :mod:`.tree`, its leaves in :mod:`.behaviours`. Variants are configs
(``configs/MoveBucket/{default,paper}.yaml``):
- paper: the seed's method: thin rim -> both grippers on the rim, thick -> hug; the paper's PID
  gains; one attempt.
- default: every bucket is hugged (under the lip; see the config for why), faster yaw gains,
  re-grasp after a slip.

The target (the platform at the origin, its top at 0.1 m) is a fact of the task; the bucket is
perceived. Nothing here imports the simulator.
"""
from __future__ import annotations

import numpy as np

from az_manipulator.perception.objects import object_cloud
from az_manipulator.policies.bucket.config import MoveBucketConfig
from az_manipulator.policies.bucket.episode import BucketEpisode
from az_manipulator.policies.bucket.perception import bucket_view
from az_manipulator.policies.bucket.tracking import BucketTracker
from az_manipulator.policies.bucket.tree import build_tree
from az_manipulator.policies.dual_arm import DualArmPolicy
from az_manipulator.robot_geometry import BASE_XY


def load_bucket_config(config) -> MoveBucketConfig:
    if isinstance(config, MoveBucketConfig):
        return config
    return MoveBucketConfig.load(config or "default")


class MoveBucketPolicy(DualArmPolicy):
    TASK, DONE_LEAF, DONE_WORD = "MoveBucket", "HoldDelivered", "delivered"

    def __init__(self, env_name: str = "MoveBucket-v0", config=None):
        self.cfg = load_bucket_config(config)
        super().__init__(env_name, self.cfg)

    def new_episode(self) -> BucketEpisode:
        b = self.cfg.belief
        return BucketEpisode(tracker=BucketTracker(b.smoothing, b.gate_m, self.cfg.done.upright_radius_tol))

    def task_tree(self, board):
        return build_tree(board, self, self.cfg)

    # ------------------------------------------------------------------ perception
    def object_cloud(self, obs: dict, q: np.ndarray) -> np.ndarray:
        """The bucket's points this step: the largest object near the base in the camera cloud."""
        p = self.cfg.perception
        return object_cloud(obs, q[BASE_XY], p)

    def lift_reference_z(self, q: np.ndarray) -> float | None:
        """The height a held bucket's rim is predicted from (``belief.held_reference``): the hands'
        mean height, or None for the height actuator's."""
        if self.cfg.belief.held_reference == "height_actuator":
            return None
        return float(np.mean([T[2, 3] for T in self.kinematics.forward(q).values()]))

    def perceive(self, obs: dict, q: np.ndarray) -> None:
        view = bucket_view(self.object_cloud(obs, q), self.cfg.perception)
        self.tracker.update(view, q, self.lift_reference_z(q) if self.tracker.held else None)
        if view.seen and not self.episode.standing_height_m:
            # The bucket starts on the floor: its first rim height is its standing height.
            self.episode.standing_height_m = float(view.rim_z)
        self.board.update(q=q, rim_seen=view.seen, bucket_centre=self.tracker.centre)
