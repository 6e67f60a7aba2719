"""The pipeline every task policy shares:

    observation -> features (perceive) -> tree tick -> MotionCommand -> IK -> PID -> action

Subclasses write ``perceive`` (update the feature board from the observation) and
``build_tree`` (the task's behavior tree over that board). The base turns the command the tree
published into joint targets (Drake IK for gripper targets, or a joint target directly) and
the PID/low-pass controller into the normalized action, and keeps the time of each stage.

Transient trouble (nothing seen yet, an IK failure) never raises inside ``act``: the robot
holds its targets and ``failure_reason`` says why. A malformed observation raises
:class:`ObservationError` at the first call.
"""
from __future__ import annotations

import time
from collections import defaultdict

import numpy as np

from ..behavior.leaves import COMMAND_KEY, MotionCommand
from ..behavior.blackboard import FeatureBoard
from ..behavior.runner import TreeRunner
from ..control.action import FingerCommand
from ..control.joint_controller import JointController
from ..obs_format import TASK_ARMS, check_observation, qpos_from_agent
from ..planning.ik import RobotKinematics

STAGES = ("perceive", "tree", "ik", "control")


def task_of(env_name: str) -> str:
    task = env_name.split("-")[0].split("_")[0]
    if task not in TASK_ARMS:
        raise ValueError(f"unknown task in env name {env_name!r}; tasks: {sorted(TASK_ARMS)}")
    return task


class Policy:
    """Base of the task policies. ``act(obs)`` follows the challenge interface."""

    obs_mode = "pointcloud"

    def __init__(self, env_name: str, config=None):
        self.env_name = env_name
        self.task = task_of(env_name)
        self.arms = TASK_ARMS[self.task]
        self.config = config
        self.kinematics = RobotKinematics(self.arms)
        self.controller = JointController(self.arms)
        self.timings: dict[str, list[float]] = defaultdict(list)
        self.board: FeatureBoard | None = None
        self.runner: TreeRunner | None = None
        self.reset()

    # ------------------------------------------------------------------ subclass hooks
    def perceive(self, obs: dict, q: np.ndarray) -> None:
        raise NotImplementedError

    def build_tree(self, board: FeatureBoard):
        raise NotImplementedError

    # ------------------------------------------------------------------ lifecycle
    def reset(self) -> None:
        if self.board is not None:
            self.board.close()
        self.board = FeatureBoard()
        self.runner = TreeRunner(self.build_tree(self.board))
        self.controller.reset()
        self._checked = False
        self.step_count = 0
        self.q_target: np.ndarray | None = None
        self.fingers: dict[str, FingerCommand] = {}
        self.failure_reason: str | None = None

    @property
    def behavior_state(self) -> str:
        return self.runner.active_path() if self.runner is not None else ""

    def act(self, obs: dict) -> np.ndarray:
        if not self._checked:
            check_observation(obs, self.task)
            self._checked = True
        t0 = time.perf_counter()
        q = qpos_from_agent(np.asarray(obs["agent"], dtype=np.float64), self.arms)
        self.perceive(obs, q)
        t1 = time.perf_counter()
        self.board.set(COMMAND_KEY, None)
        self.runner.tick()
        command: MotionCommand | None = self.board.get(COMMAND_KEY, None)
        t2 = time.perf_counter()
        if command is not None:
            self._apply_command(command, q)
        if self.runner.last_failure:
            self.failure_reason = f"{self.runner.last_failure}: {self.runner.last_failure_message}"
        t3 = time.perf_counter()
        target = q if self.q_target is None else self.q_target
        action = self.controller.step(q, target, fingers=self.fingers or None)
        t4 = time.perf_counter()
        for name, dt in zip(STAGES, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
            self.timings[name].append(dt)
        self.step_count += 1
        return np.asarray(action, dtype=np.float32)

    def _apply_command(self, command: MotionCommand, q: np.ndarray) -> None:
        for side, f in command.fingers.items():
            self.fingers[side] = f if isinstance(f, FingerCommand) else FingerCommand[str(f).upper()]
        if command.joint_target is not None:
            self.q_target = np.asarray(command.joint_target, dtype=np.float64)
        elif command.gripper_targets:
            result = self.kinematics.solve_ik(q, list(command.gripper_targets), **command.options)
            self.board.set("ik_result", result)
            if result.success:
                self.q_target = result.q
            else:
                # Reported, not hidden: the tree sees ik_result and the log says why; the robot
                # keeps its previous target instead of jumping to an unverified one.
                self.failure_reason = f"IK failed for {command.source}: {result.failure}"


class MotionsBase:
    """Base of a policy's leaf builders: shorthands to the policy's config, board and state.
    Looked up per call, since ``reset()`` makes a new board."""

    def __init__(self, policy):
        self.p = policy

    @property
    def cfg(self):
        return self.p.cfg

    @property
    def board(self):
        return self.p.board

    def q(self) -> np.ndarray:
        return self.board.get("q")

    def held_target(self) -> np.ndarray:
        """Where the robot was last sent (not where it sagged to): the joint target to keep."""
        return (self.p.q_target if self.p.q_target is not None else self.q()).copy()

