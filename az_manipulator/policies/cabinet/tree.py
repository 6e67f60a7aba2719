"""The cabinet policies' behavior trees, built from the config (the seed's and our better ones).

- paper: the seed's trees. Drawer: pre-grasp, grasp, close, drive the base back (arm frozen)
  until open. Door: pre-grasp, grasp, close, drive the base diagonally away from the hinge
  side until ajar, let go, go round the free edge and pry the door with the base.
- default: the drawer is pulled along a line target by the whole body and re-grasped when the
  handle slips; the door is led round the estimated hinge on its handle (the hand a little ahead
  of the door each step, the base following by IK), and pushed from behind its free edge when
  the handle is lost with the door ajar. Failed sub-goals retry with the next-best grasp, and
  after every attempt failed the tree starts over, so the whole episode is used.

Both let go (or keep holding, paper drawer) and hold still once open: success needs the link
static for 10 steps. The default door keeps holding a door hinged at its top edge (a flap-up let
go falls shut).
"""
from __future__ import annotations

import py_trees

from az_manipulator.behavior.blackboard import FeatureBoard
from az_manipulator.behavior.retry import RetryWithNextGrasp
from az_manipulator.policies.cabinet.behaviours import (CabinetRobot, CloseGripper, FindHandle, Grasp, HoldStill,
                                                        LookCloser, PreGrasp, let_go)
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.opening_behaviours import (PULL_DRAWER, PUSH_DOOR, SWING_DOOR, CloseOnEdge,
                                                                DoorAjar, DoorCracked, DoorOpen, GoRoundEdge,
                                                                GoToEdge, HoldsLiftedDoor, ReachBehindDoor, ReachEdge)

Sequence = py_trees.composites.Sequence
Selector = py_trees.composites.Selector


def _grasp(board, robot, cfg) -> list:
    """Let go of what is held, merge the handle afresh, then reach, grasp and close on it."""
    return [let_go(board, robot, cfg), FindHandle("RefreshHandle", board, robot, cfg, cfg.tree.find_handle_steps),
            PreGrasp("PreGrasp", board, robot, cfg), Grasp("Grasp", board, robot, cfg),
            CloseGripper("CloseGripper", board, robot, cfg)]


def finish_steps(board, robot, cfg) -> list:
    if not cfg.tree.release_at_end:
        return [HoldStill("HoldOpen", board, robot, cfg, fingers="close", where_it_is=cfg.tree.hold_where_it_is)]
    release = [let_go(board, robot, cfg, "AfterOpen"), HoldStill("HoldStill", board, robot, cfg)]
    if cfg.door is None or not cfg.door.hold_lifted:
        return release
    # A flap-up let go falls shut: it is held where the hand is (its last target pulls into the stop).
    hold_up = Sequence("HoldUp", memory=True, children=[
        HoldsLiftedDoor("HoldsLiftedDoor", board, cfg),
        HoldStill("HoldLifted", board, robot, cfg, fingers="close", where_it_is=True)])
    return [Selector("Finish", memory=True, children=[hold_up, Sequence("Release", memory=True, children=release)])]


def _root(name: str, steps: list, board, robot, cfg) -> py_trees.behaviour.Behaviour:
    task = Sequence(name, memory=True, children=steps)
    if cfg.tree.retry_whole_task:
        return task  # a failed root restarts on the next tick: the episode's time is used
    return Selector(f"{name}OrGiveUp", memory=True, children=[task, HoldStill("GaveUp", board, robot, cfg)])


def _find(board, robot, cfg) -> FindHandle:
    """Find the handle from the start pose (``look.search: hold``, the seed) or look again from
    nearer when it is too small to see (``approach``)."""
    find = LookCloser if cfg.look.search == "approach" else FindHandle
    return find("FindHandle", board, robot, cfg, cfg.handle.never_seen_steps)


def drawer_tree(board: FeatureBoard, robot: CabinetRobot, cfg: CabinetPolicyConfig) -> py_trees.behaviour.Behaviour:
    pull = PULL_DRAWER[cfg.drawer.pull]("PullOpen", board, robot, cfg)
    attempt = Sequence("GraspAndPull", memory=True, children=_grasp(board, robot, cfg) + [pull])
    tries = RetryWithNextGrasp("TryGrasps", attempt, board, cfg.tree.max_attempts)
    return _root("OpenCabinetDrawer", [_find(board, robot, cfg), tries] + finish_steps(board, robot, cfg), board, robot, cfg)


def push_open(board, robot, cfg, suffix: str = "") -> py_trees.behaviour.Behaviour:
    """Go round the free edge of an ajar door and push its back face (``door.push``: the hand on
    an arc, or the seed's pry with the base)."""
    return Sequence(f"PushOpen{suffix}", memory=True, children=[
        GoRoundEdge(f"GoRoundEdge{suffix}", board, robot, cfg), ReachBehindDoor(f"ReachBehindDoor{suffix}", board, robot, cfg),
        PUSH_DOOR[cfg.door.push](f"PushDoor{suffix}", board, robot, cfg)])


def edge_branch(board, robot, cfg) -> py_trees.behaviour.Behaviour:
    """A door just ajar (a thin pinch cracked it, or slipped off it): let go, take the free edge
    between the fingers from beyond it and swing the door on the edge."""
    return Sequence("EdgeBranch", memory=True, children=[
        DoorCracked("DoorCracked", board, cfg), let_go(board, robot, cfg, "ToEdge"),
        GoToEdge("GoToEdge", board, robot, cfg), ReachEdge("ReachEdge", board, robot, cfg),
        CloseOnEdge("CloseOnEdge", board, robot, cfg),
        SWING_DOOR[cfg.door.swing]("SwingByEdge", board, robot, cfg, cfg.door.goal_rad, by_edge=True)])


def door_tree(board: FeatureBoard, robot: CabinetRobot, cfg: CabinetPolicyConfig) -> py_trees.behaviour.Behaviour:
    d = cfg.door
    seed_swing = d.swing == "base"  # the seed: swing until ajar, then always let go and pry it further
    swing = SWING_DOOR[d.swing]("SwingOpen", board, robot, cfg, d.pull_until_rad if seed_swing else d.goal_rad)
    grasp_and_swing = _grasp(board, robot, cfg) + [swing]
    if seed_swing:
        grasp_and_swing += [let_go(board, robot, cfg, "ToPry"), push_open(board, robot, cfg, "Pry")]
    push_branch = Sequence("PushBranch", memory=True, children=[
        DoorAjar("DoorAjar", board, cfg), let_go(board, robot, cfg, "ToPush"), push_open(board, robot, cfg)])
    branches = [DoorOpen("DoorOpen", board, cfg)]
    if d.edge_grip and not seed_swing:  # where its condition holds, before the push
        branches.append(edge_branch(board, robot, cfg))
    branches.append(push_branch)
    open_door = Selector("OpenDoor", memory=True, children=branches + [
        Sequence("GraspAndSwing", memory=True, children=grasp_and_swing)])
    tries = RetryWithNextGrasp("TryOpen", open_door, board, cfg.tree.max_attempts)
    return _root("OpenCabinetDoor", [_find(board, robot, cfg), tries] + finish_steps(board, robot, cfg), board, robot, cfg)
