"""Behavior-tree building blocks on py_trees: a feature blackboard, conditions, budgeted actions,
retry-with-next-grasp, and helpers to tick, log and draw a tree."""
from az_manipulator.behavior.blackboard import FeatureBoard
from az_manipulator.behavior.leaves import (COMMAND_KEY, NEVER, Action, Condition, Do, GripperAction, GuardedAction,
                                            JointAction, MotionCommand, Wait)
from az_manipulator.behavior.render import render_tree
from az_manipulator.behavior.retry import GRASP_INDEX_KEY, RetryWithNextGrasp
from az_manipulator.behavior.runner import TreeRunner, active_path, last_failure, tick_once

__all__ = ["FeatureBoard", "Condition", "Action", "GripperAction", "JointAction", "MotionCommand", "Wait",
           "GuardedAction", "Do", "NEVER",
           "COMMAND_KEY", "RetryWithNextGrasp", "GRASP_INDEX_KEY", "TreeRunner", "tick_once", "active_path",
           "last_failure", "render_tree"]
