"""MoveBucket: take the bucket with both arms (rim grasp or hug), lift it, carry it onto the
platform upright, set it down, let go, back off.

    point cloud -> rim estimate (+ lip underside, handle clutter) -> belief
      -> tree -> dual-arm IK once per hold (pre-pose, hold pose) -> joint targets -> PID

The tree reads like the paper's diagram, with conditions instead of step counters:

    MoveBucket
      SeeBucket                              wait until the rim is perceived
      DeliverBucket (re-checked every step)
        Delivered? -> HoldDelivered          on the platform, hands off: keep still
        Attempt (at most max_attempts)
          MoveIt: TakeIt -> Carry -> SetDown -> LetGo -> BackOff
            TakeIt: GraspRim: thin rim (and the variant grasps thin rims)? -> PlanGrasp
                              -> ReachPrePose -> TakeHold (lower, close) -> Lift
                    or HugBody: the other buckets -> PlanHug -> ReachPrePose
                              -> TakeHold (squeeze) -> Lift
                    (a failed grasp does not fall through to a hug: it is a failed attempt)
          or, when a step failed (a slip: the rim seen below the hands): LetGo -> BackOff,
          then the next attempt plans a new hold from what is seen then (re-grasp)
        GaveUp -> hold still

Variants are configs (``configs/MoveBucket_{paper,default}.yaml``):
- paper: the seed's method: thin rim -> both grippers on the rim, thick -> hug; the paper's PID
  gains; one attempt.
- default: every bucket is hugged (under the lip; see the config for why), faster yaw gains,
  re-grasp after a slip.

The target (the platform at the origin, its top at 0.1 m) is a fact of the task; the bucket is
perceived. Nothing here imports the simulator.
"""
from __future__ import annotations

import numpy as np
import py_trees

from az_manipulator.behavior.leaves import Condition, Do
from az_manipulator.policies.bucket_config import MoveBucketConfig
from az_manipulator.policies.bucket_motions import BucketMotions
from az_manipulator.policies.bucket_perception import bucket_view
from az_manipulator.policies.bucket_tracking import BucketTracker
from az_manipulator.policies.dual_arm import DualArmPolicy, largest_object, object_points

Sequence = py_trees.composites.Sequence
Selector = py_trees.composites.Selector


def load_bucket_config(config) -> MoveBucketConfig:
    if isinstance(config, MoveBucketConfig):
        return config
    return MoveBucketConfig.load(config or "default")


class MoveBucketPolicy(DualArmPolicy):
    TASK, DONE_LEAF, DONE_WORD = "MoveBucket", "HoldDelivered", "delivered"

    def __init__(self, env_name: str = "MoveBucket-v0", config=None):
        self.cfg = load_bucket_config(config)
        self.motions = BucketMotions(self)
        self.tracker = BucketTracker(self.cfg.belief.smoothing, self.cfg.belief.gate_m)
        self.plan: dict = {}
        super().__init__(env_name, self.cfg)

    def reset(self) -> None:
        self.tracker = BucketTracker(self.cfg.belief.smoothing, self.cfg.belief.gate_m)
        self.plan = {}
        super().reset()

    # ------------------------------------------------------------------ perception
    def object_cloud(self, obs: dict, q: np.ndarray) -> np.ndarray:
        """The bucket's points this step: the largest object near the base in the camera cloud."""
        p = self.cfg.perception
        return largest_object(object_points(obs, q[:2], p), p)

    def perceive(self, obs: dict, q: np.ndarray) -> None:
        view = bucket_view(self.object_cloud(obs, q), self.cfg.perception)
        self.tracker.update(view, q)
        if view.seen and not self.board.get("bucket_height_m", None):
            # The bucket starts on the floor: its first rim height is its standing height.
            self.board.set("bucket_height_m", float(view.rim_z))
        self.board.update(q=q, rim_seen=view.seen, bucket_centre=self.tracker.centre)

    # ------------------------------------------------------------------ tree
    def build_tree(self, board):
        mo = self.motions
        grasp = Sequence("GraspRim", memory=True, children=[
            Condition("ThinRim", mo.grasp_branch), mo.plan_grasp(), mo.reach_pre("ReachPreGrasp"),
            mo.take_hold("CloseOnRim"), mo.lift()])
        hug = Sequence("HugBody", memory=True, children=[
            Condition("HugIt", lambda: not mo.grasp_branch()), mo.plan_hug(), mo.reach_pre("ReachPreHug"),
            mo.take_hold("Squeeze"), mo.lift()])
        take = Selector("TakeIt", memory=True, children=[grasp, hug])
        move = Sequence("MoveIt", memory=True, children=[take, mo.carry(), mo.set_down(), mo.let_go(), mo.back_off()])
        recover = Sequence("AfterFailure", memory=True, children=[
            mo.let_go("LetGoAfterFailure"), mo.back_off("BackOffAfterFailure"), Condition("TryAgain", lambda: False)])
        attempt = Sequence("Attempt", memory=True, children=[
            Condition("AttemptsLeft", mo.attempts_left), Do("CountAttempt", mo.count_attempt),
            Selector("MoveOrRecover", memory=True, children=[move, recover])])
        delivered = Sequence("Delivered", memory=True, children=[Condition("BucketDelivered", mo.delivered),
                                                                 mo.hold_still("HoldDelivered")])
        deliver = Selector("DeliverBucket", memory=False, children=[delivered, attempt, mo.hold_still("GaveUp")])
        return Sequence("MoveBucket", memory=True, children=[mo.see_bucket(), deliver])
