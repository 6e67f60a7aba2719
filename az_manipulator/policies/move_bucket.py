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

from az_manipulator.behavior.leaves import Condition
from az_manipulator.control.joint_controller import JointController
from az_manipulator.policies.base import Policy
from az_manipulator.policies.bucket_config import MoveBucketConfig
from az_manipulator.policies.bucket_motions import BucketMotions
from az_manipulator.policies.bucket_perception import bucket_cluster, bucket_view, object_points
from az_manipulator.policies.bucket_tracking import BucketTracker
from az_manipulator.policies.chair_bucket_leaves import Do
from az_manipulator.policies.chair_bucket_motion import arm_joints_only, control_config

Sequence = py_trees.composites.Sequence
Selector = py_trees.composites.Selector


def load_bucket_config(config) -> MoveBucketConfig:
    if isinstance(config, MoveBucketConfig):
        return config
    return MoveBucketConfig.load(config or "default")


class MoveBucketPolicy(Policy):
    def __init__(self, env_name: str = "MoveBucket-v0", config=None):
        self.cfg = load_bucket_config(config)
        self.motions = BucketMotions(self)
        self.tracker = BucketTracker(self.cfg.belief.smoothing, self.cfg.belief.gate_m)
        self.plan: dict = {}
        super().__init__(env_name, self.cfg)
        if self.task != "MoveBucket":
            raise ValueError(f"MoveBucketPolicy drives MoveBucket, not {env_name!r}")
        self.controller = JointController(self.arms, control_config(self.cfg.control.yaw_kp, self.cfg.control.yaw_ki))
        self.arm_joint_mask = arm_joints_only()

    def reset(self) -> None:
        self.tracker = BucketTracker(self.cfg.belief.smoothing, self.cfg.belief.gate_m)
        self.plan = {}
        super().reset()

    # ------------------------------------------------------------------ perception
    def perceive(self, obs: dict, q: np.ndarray) -> None:
        p = self.cfg.perception
        view = bucket_view(bucket_cluster(object_points(obs, q[:2], p), p), p)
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

    # ------------------------------------------------------------------ reporting
    def act(self, obs: dict) -> np.ndarray:
        action = super().act(obs)
        self.failure_reason = self._why()
        return action

    def _why(self) -> str | None:
        """What an episode ending now failed on: the active leaf, and the last failure if any."""
        tip = self.runner.root.tip()
        active = f"{tip.name}: {tip.feedback_message}" if tip is not None and tip.feedback_message else \
            (tip.name if tip is not None else None)
        last = self.runner.last_failure_message
        if tip is not None and tip.name == "HoldDelivered":
            return None if last is None else f"delivered (earlier: {last})"
        if last is None:
            return f"in {active}"
        return last if tip is not None and tip.name == self.runner.last_failure else f"in {active} after {last}"
