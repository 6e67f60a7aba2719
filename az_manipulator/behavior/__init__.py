"""Behavior-tree building blocks on py_trees: a feature blackboard, behaviour base classes
(conditions, budgeted motions, bookkeeping), retry-with-next-grasp, and helpers to tick, log
and draw a tree."""
from az_manipulator.behavior.behaviours import (BoardBehaviour, BookkeepingBehaviour, ConditionBehaviour,
                                                MotionBehaviour)
from az_manipulator.behavior.blackboard import FeatureBoard
from az_manipulator.behavior.leaves import COMMAND_KEY, NEVER, MotionCommand
from az_manipulator.behavior.render import render_tree
from az_manipulator.behavior.retry import GRASP_INDEX_KEY, RetryWithNextGrasp
from az_manipulator.behavior.runner import TreeRunner, active_path, last_failure, tick_once

__all__ = ["FeatureBoard", "BoardBehaviour", "ConditionBehaviour", "MotionBehaviour", "BookkeepingBehaviour",
           "MotionCommand", "NEVER", "COMMAND_KEY", "RetryWithNextGrasp", "GRASP_INDEX_KEY", "TreeRunner",
           "tick_once", "active_path", "last_failure", "render_tree"]
