"""The PushChair tree, read like the paper's diagram, with conditions instead of step counters:

    PushChair
      SeeChair                              wait until the chair is perceived
      PlaceChair (re-checked every step)
        Placed?  -> HoldPlaced              within tolerance and at rest: keep still (success
                                            needs the chair static for 10 steps)
        Attempt (at most 1 + max_nudges)
          MoveChair: (holding it already, or [GoBehind] -> HugPosture -> Engage -> HoldChair)
                     -> Carry [-> BackOff]
          or, when a step of it failed: BackOff, then the next attempt
        GaveUp -> hold still

The config's ``Literal`` fields pick classes here, once: ``go_behind.when`` whether GoBehind is
in the tree, ``carry.method`` which Carry, ``settle.finish`` whether the robot lets go (BackOff
after Carry, and "placed" asks for the hands off).
"""
from __future__ import annotations

import py_trees

from az_manipulator.behavior.blackboard import FeatureBoard
from az_manipulator.policies.chair.behaviours import (BackOff, Carry, ChairPlaced, ChairPlacedAndFree, Engage,
                                                      GoBehind, HandsOn, HoldChair, HoldingChair, HugPosture,
                                                      SeeChair, TurnAndWatchCarry)
from az_manipulator.policies.chair.config import PushChairConfig
from az_manipulator.policies.dual_arm import AttemptsLeft, CountAttempt, DualArmRobot, HoldStill, Never

Sequence = py_trees.composites.Sequence
Selector = py_trees.composites.Selector

GO_BEHIND = {"target_off_line": True, "never": False}  # go_behind.when -> GoBehind in the tree
CARRY = {"turn_and_watch": TurnAndWatchCarry, "keep_heading": Carry}  # carry.method -> its class
PLACED = {"let_go": ChairPlacedAndFree, "keep_hugging": ChairPlaced}  # settle.finish -> "placed"
LETS_GO = {"let_go": True, "keep_hugging": False}  # settle.finish -> BackOff after Carry


def build_tree(board: FeatureBoard, robot: DualArmRobot, cfg: PushChairConfig) -> py_trees.behaviour.Behaviour:
    b = cfg.budgets

    def motion(cls, name: str, budget: int):
        return cls(name, board, robot, cfg, budget)

    go_behind = [motion(GoBehind, "GoBehind", b.go_behind_steps)] if GO_BEHIND[cfg.go_behind.when] else []
    take_hold = Sequence("TakeHold", memory=True, children=[
        HandsOn("HandsOn", board), *go_behind, motion(HugPosture, "HugPosture", b.hug_steps),
        motion(Engage, "Engage", b.engage_steps), HoldChair("HoldChair", board)])
    hugged = Selector("Hugged", memory=True, children=[HoldingChair("HoldingChair", board), take_hold])
    steps = [hugged, motion(CARRY[cfg.carry.method], "Carry", b.carry_steps)]
    if LETS_GO[cfg.settle.finish]:  # keep_hugging: a further round while still hugging is the seed's "nudge"
        steps.append(motion(BackOff, "BackOff", b.settle_steps))
    move_or_back_off = Selector("MoveOrBackOff", memory=True, children=[
        Sequence("MoveChair", memory=True, children=steps),
        Sequence("AfterFailure", memory=True, children=[
            motion(BackOff, "BackOffAfterFailure", b.settle_steps), Never("TryAgain", board)])])
    attempt = Sequence("Attempt", memory=True, children=[
        AttemptsLeft("AttemptsLeft", board, 1 + cfg.settle.max_nudges), CountAttempt("CountAttempt", board),
        move_or_back_off])
    placed = Sequence("Placed", memory=True, children=[
        PLACED[cfg.settle.finish]("ChairPlaced", board, cfg), HoldStill("HoldPlaced", board, robot)])
    place = Selector("PlaceChair", memory=False, children=[placed, attempt, HoldStill("GaveUp", board, robot)])
    see = SeeChair("SeeChair", board, robot, b.see_steps)
    return Sequence("PushChair", memory=True, children=[see, place])
