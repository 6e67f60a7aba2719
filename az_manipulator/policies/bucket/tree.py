"""The MoveBucket tree, read like the paper's diagram, with conditions instead of step counters:

    MoveBucket
      SeeBucket                              wait until the rim is perceived
      DeliverBucket (re-checked every step)
        Delivered? -> HoldDelivered          on the platform, hands off: keep still
        Attempt (at most max_attempts)
          MoveIt: TakeIt -> Carry -> SetDown -> LetGo -> BackOff
            TakeIt: [GraspRim: thin rim? -> PlanGrasp -> ReachPreGrasp -> CloseOnRim -> Lift]
                    or HugBody: [thick rim?] -> PlanHug -> ReachPreHug -> Squeeze -> Lift
                    (a failed grasp does not fall through to a hug: it is a failed attempt)
          or, when a step failed (a slip: the rim seen below the hands): LetGo -> BackOff,
          then the next attempt plans a new hold from what is seen then (re-grasp)
        GaveUp -> hold still

``decision.hold`` picks the branches here, once: ``hug_all`` builds TakeIt with HugBody alone
(every bucket hugged), ``grasp_thin_rims`` (the seed's) with GraspRim first and HugBody for the
thick rims.
"""
from __future__ import annotations

import py_trees

from az_manipulator.behavior.blackboard import FeatureBoard
from az_manipulator.policies.bucket.behaviours import (BackOff, BucketRobot, BucketDelivered, Carry, CloseOnRim,
                                                       CountAttemptHandsOn, LetGo, Lift, PlanGrasp, PlanHug,
                                                       ReachPrePose, SeeBucket, SetDown, Squeeze, ThickRim, ThinRim)
from az_manipulator.policies.bucket.config import MoveBucketConfig
from az_manipulator.policies.dual_arm import AttemptsLeft, HoldStill, Never

Sequence = py_trees.composites.Sequence
Selector = py_trees.composites.Selector

GRASPS_THIN_RIMS = {"hug_all": False, "grasp_thin_rims": True}  # decision.hold -> GraspRim in the tree


def build_tree(board: FeatureBoard, robot: BucketRobot, cfg: MoveBucketConfig) -> py_trees.behaviour.Behaviour:
    b = cfg.budgets

    def motion(cls, name: str, budget: int):
        return cls(name, board, robot, cfg, budget)

    def take(plan, reach: str, hold) -> list:
        return [plan, motion(ReachPrePose, reach, b.reach_steps), hold, motion(Lift, "Lift", b.lift_steps)]

    hug_steps = take(PlanHug("PlanHug", board, robot, cfg), "ReachPreHug", motion(Squeeze, "Squeeze", b.hold_steps))
    if GRASPS_THIN_RIMS[cfg.decision.hold]:
        grasp = Sequence("GraspRim", memory=True, children=[
            ThinRim("ThinRim", board),
            *take(PlanGrasp("PlanGrasp", board, robot, cfg), "ReachPreGrasp",
                  motion(CloseOnRim, "CloseOnRim", b.hold_steps))])
        branches = [grasp, Sequence("HugBody", memory=True, children=[ThickRim("HugIt", board), *hug_steps])]
    else:
        branches = [Sequence("HugBody", memory=True, children=hug_steps)]
    move = Sequence("MoveIt", memory=True, children=[
        Selector("TakeIt", memory=True, children=branches), motion(Carry, "Carry", b.carry_steps),
        motion(SetDown, "SetDown", b.set_down_steps), motion(LetGo, "LetGo", b.release_steps),
        motion(BackOff, "BackOff", b.release_steps)])
    recover = Sequence("AfterFailure", memory=True, children=[
        motion(LetGo, "LetGoAfterFailure", b.release_steps), motion(BackOff, "BackOffAfterFailure", b.release_steps),
        Never("TryAgain", board)])
    attempt = Sequence("Attempt", memory=True, children=[
        AttemptsLeft("AttemptsLeft", board, cfg.done.max_attempts), CountAttemptHandsOn("CountAttempt", board),
        Selector("MoveOrRecover", memory=True, children=[move, recover])])
    delivered = Sequence("Delivered", memory=True, children=[
        BucketDelivered("BucketDelivered", board, cfg), HoldStill("HoldDelivered", board, robot)])
    deliver = Selector("DeliverBucket", memory=False, children=[delivered, attempt, HoldStill("GaveUp", board, robot)])
    return Sequence("MoveBucket", memory=True, children=[SeeBucket("SeeBucket", board, robot, b.see_steps), deliver])
