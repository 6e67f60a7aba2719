"""What the two dual-arm task packages (:mod:`.chair`, :mod:`.bucket`) share and nothing else
uses: the policy base with its own yaw gains and failure report, the episode-state base, and the
behaviour bases every one of their leaves is built on (a joint target each step, the hands as
the episode says). A task package never imports the other; both import this module.

Generic pieces live in the generic layers: the cut of the cloud to the object in
:mod:`az_manipulator.perception.objects`, hand postures solved once by IK in
:mod:`az_manipulator.planning.postures`, base velocity targets in
:mod:`az_manipulator.control.base_velocity`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from az_manipulator.behavior.behaviours import BookkeepingBehaviour, ConditionBehaviour, MotionBehaviour
from az_manipulator.behavior.blackboard import FeatureBoard
from az_manipulator.behavior.leaves import NEVER, MotionCommand
from az_manipulator.control.base_velocity import control_config
from az_manipulator.control.joint_controller import JointController
from az_manipulator.planning.ik import RobotKinematics
from az_manipulator.policies.base import Policy
from az_manipulator.robot_geometry import ARM, BOTH_ARMS, SIDES

EPISODE_KEY = "episode"  # the board key of the episode's one state object


def arm_joints_only() -> np.ndarray:
    """Mask over the ``BOTH_ARMS`` slice that leaves the fingers out: their position follows the
    open/close command, not the arm's joint target, so "posture reached" must not wait for them."""
    mask = np.zeros(BOTH_ARMS.stop - BOTH_ARMS.start, bool)
    for side in SIDES:
        mask[ARM[side].start - BOTH_ARMS.start:ARM[side].stop - BOTH_ARMS.start] = True
    return mask


# ---------------------------------------------------------------------- episode state
@dataclass
class DualArmEpisode:
    """What a dual-arm episode remembers across ticks (one object on the board, ``EPISODE_KEY``).
    Subclasses add the task's belief about its object and what the hands hold."""
    attempts: int = 0  # attempts counted so far
    hands_off: bool = False  # the robot let go and backed off: the object stands free

    def fingers(self) -> dict:
        """The finger command (side -> "open" | "close") of every joint-target leaf."""
        raise NotImplementedError


# ---------------------------------------------------------------------- what a leaf may ask the policy
class DualArmRobot(Protocol):
    """The policy as its leaves see it: fixed facts (kinematics, the arm mask) and where the
    robot was last sent; looked up per tick, so a leaf never keeps a stale copy."""
    kinematics: RobotKinematics
    arm_joint_mask: np.ndarray

    def held_target(self) -> np.ndarray: ...

    def kp_xy(self) -> float: ...

    def kp_yaw(self) -> float: ...


# ---------------------------------------------------------------------- behaviour bases
class _EpisodeAccess:
    """Shorthands of a leaf reading ``q`` and the episode object from its board."""

    @property
    def q(self) -> np.ndarray:
        return self.keys.get("q")

    @property
    def episode(self):
        return self.keys.get(EPISODE_KEY)


class EpisodeCondition(_EpisodeAccess, ConditionBehaviour):
    """A side-effect-free question about the episode (and this step's ``q``)."""
    READS = ("q", EPISODE_KEY)


class EpisodeBookkeeping(_EpisodeAccess, BookkeepingBehaviour):
    """One change to the episode object between the steps of a sequence."""
    READS = ("q",)
    WRITES = (EPISODE_KEY,)


class JointTargetMotion(_EpisodeAccess, MotionBehaviour):
    """A motion publishing a joint target each tick with the episode's finger command."""
    READS = ("q", EPISODE_KEY)

    def __init__(self, name: str, board: FeatureBoard, robot: DualArmRobot, budget_steps: int):
        super().__init__(name, board, budget_steps)
        self.robot = robot

    def joint_command(self, q_target: np.ndarray) -> MotionCommand:
        return MotionCommand(self.name, (), np.asarray(q_target, float), self.episode.fingers())

    def arms_reached(self, q_goal: np.ndarray, tol_rad: float) -> bool:
        """Every arm joint (fingers left out) within ``tol_rad`` of ``q_goal``'s."""
        err = np.abs(self.q[BOTH_ARMS] - q_goal[BOTH_ARMS])[self.robot.arm_joint_mask]
        return bool(np.max(err) <= tol_rad)


class KeepTarget(JointTargetMotion):
    """Hold the last joint target until :meth:`done` (or the budget ends)."""

    def start(self) -> None:
        self.q_hold = self.robot.held_target()

    def command(self) -> MotionCommand:
        return self.joint_command(self.q_hold)


class HoldStill(KeepTarget):
    """Keep the last target until the episode ends: a placed object must be left static."""

    def __init__(self, name: str, board: FeatureBoard, robot: DualArmRobot):
        super().__init__(name, board, robot, NEVER)

    def done(self) -> bool:
        return False


class Never(ConditionBehaviour):
    """Always false: ends a sequence as FAILURE on purpose (a recovery branch that must not count
    as the task done)."""

    def holds(self) -> bool:
        return False


class AttemptsLeft(EpisodeCondition):
    """Fewer than ``max_attempts`` attempts counted so far."""

    def __init__(self, name: str, board: FeatureBoard, max_attempts: int):
        super().__init__(name, board)
        self.max_attempts = max_attempts

    def holds(self) -> bool:
        return self.episode.attempts < self.max_attempts


class CountAttempt(EpisodeBookkeeping):
    def apply(self) -> None:
        self.episode.attempts += 1


# ---------------------------------------------------------------------- policy
class DualArmPolicy(Policy):
    """Base of the dual-arm task policies: the task check, the policy's own base gains, the arm
    mask without fingers, the episode object on the board, and the failure report after each
    ``act``.

    Subclasses set ``TASK``, ``DONE_LEAF`` (the leaf that holds a finished task still) and
    ``DONE_WORD`` (how the report says the task was done), and write ``new_episode`` and
    ``task_tree``."""

    TASK = ""
    DONE_LEAF = ""
    DONE_WORD = "done"

    def __init__(self, env_name: str, cfg):
        self.episode: DualArmEpisode | None = None
        super().__init__(env_name, cfg)
        if self.task != self.TASK:
            raise ValueError(f"{type(self).__name__} drives {self.TASK}, not {env_name!r}")
        self.controller = JointController(self.arms, control_config(self.cfg.control.yaw_kp, self.cfg.control.yaw_ki))
        self.arm_joint_mask = arm_joints_only()

    # ------------------------------------------------------------------ subclass hooks
    def new_episode(self) -> DualArmEpisode:
        raise NotImplementedError

    def task_tree(self, board: FeatureBoard):
        raise NotImplementedError

    # ------------------------------------------------------------------ tree and state
    def build_tree(self, board: FeatureBoard):
        self.episode = self.new_episode()
        board.set(EPISODE_KEY, self.episode)
        return self.task_tree(board)

    @property
    def tracker(self):
        """The episode's belief about the task's object."""
        return self.episode.tracker

    # ------------------------------------------------------------------ what leaves ask (DualArmRobot)
    def held_target(self) -> np.ndarray:
        """Where the robot was last sent (not where it sagged to): the joint target to keep."""
        return (self.q_target if self.q_target is not None else self.board.get("q")).copy()

    def kp_xy(self) -> float:
        return float(self.controller.config.pid.base_translation.kp)

    def kp_yaw(self) -> float:
        return float(self.controller.config.pid.base_rotation.kp)

    # ------------------------------------------------------------------ report
    def report_failure(self) -> str | None:
        """What an episode ending now failed on: the active leaf, and the last failure if any."""
        tip = self.runner.root.tip()
        active = f"{tip.name}: {tip.feedback_message}" if tip is not None and tip.feedback_message else \
            (tip.name if tip is not None else None)
        last = self.runner.last_failure_message
        if tip is not None and tip.name == self.DONE_LEAF:
            return None if last is None else f"{self.DONE_WORD} (earlier: {last})"
        if last is None:
            return f"in {active}"
        return last if tip is not None and tip.name == self.runner.last_failure else f"in {active} after {last}"
