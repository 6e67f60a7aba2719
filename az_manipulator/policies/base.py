"""The pipeline every task policy shares:

    observation -> features (perceive) -> tree tick -> MotionCommand -> IK -> PID -> action

Subclasses write ``perceive`` (update the feature board from the observation) and
``build_tree`` (the task's behavior tree over that board). The base turns the command the tree
published into joint targets (Drake IK for gripper targets, or a joint target directly) and
the PID/low-pass controller into the normalized action, and keeps the time of each stage.

Transient trouble (nothing seen yet, an IK failure) never raises inside ``act``: the robot
holds its targets and ``failure_reason`` says why. A malformed observation (keys, shapes,
dtypes) raises :class:`ObservationError` naming the field, at any call. A frame whose agent
vector holds NaN / inf / impossible values (a simulator blow-up), or a command with a
non-finite target, makes the robot hold still for that step with the reason in
``failure_reason``; the next good frame carries on. Checks: :mod:`.input_checks`.
"""
from __future__ import annotations

import time
from collections import defaultdict

import numpy as np

from ..behavior.leaves import COMMAND_KEY, MotionCommand
from ..behavior.blackboard import FeatureBoard
from ..behavior.runner import TreeRunner
from ..control.action import FingerCommand, FingerOpening, velocities_to_action
from ..control.joint_controller import JointController
from ..obs_format import TASK_ARMS, check_agent_observation, check_observation, qpos_from_agent
from ..planning.ik import RobotKinematics
from .input_checks import AgentCheck, ObservationLimits, agent_values, clean_pointcloud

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
        self.limits = ObservationLimits.load()
        self.agent_check = AgentCheck(self.arms, self.limits)
        self.timings: dict[str, list[float]] = defaultdict(list)
        self.board: FeatureBoard | None = None
        self.runner: TreeRunner | None = None
        self.reset()

    # ------------------------------------------------------------------ subclass hooks
    def perceive(self, obs: dict, q: np.ndarray) -> None:
        raise NotImplementedError

    def build_tree(self, board: FeatureBoard):
        raise NotImplementedError

    def report_failure(self) -> str | None:
        """``failure_reason`` after a good step (subclasses say where their tree is)."""
        return self.failure_reason

    # ------------------------------------------------------------------ lifecycle
    def reset(self) -> None:
        if self.board is not None:
            self.board.close()
        self.board = FeatureBoard()
        self.runner = TreeRunner(self.build_tree(self.board))
        self.controller.reset()
        self.step_count = 0
        self.held_steps = 0  # steps held still on a bad frame or command
        self.q_target: np.ndarray | None = None
        self.fingers: dict[str, FingerCommand | FingerOpening] = {}
        self.failure_reason: str | None = None
        self._reason_before_hold: str | None = None
        self._holding = False

    @property
    def behavior_state(self) -> str:
        return self.runner.active_path() if self.runner is not None else ""

    def act(self, obs: dict) -> np.ndarray:
        with_cloud = self.obs_mode == "pointcloud"  # a state-only subclass sees no cloud
        (check_observation if with_cloud else check_agent_observation)(obs, self.task)
        agent = agent_values(obs)
        problem = self.agent_check.problem(agent)
        if problem is not None:
            return self._hold(f"bad observation, holding still: {problem}")
        if self._holding:  # a good frame again: back to what the tree was saying
            self._holding, self.failure_reason = False, self._reason_before_hold
        clean = {**obs, "agent": agent}
        if with_cloud:
            clean["pointcloud"], _ = clean_pointcloud(obs["pointcloud"], self.limits.max_abs_coord_m)
        t0 = time.perf_counter()
        q = qpos_from_agent(agent, self.arms)
        self.perceive(clean, q)
        t1 = time.perf_counter()
        self.board.set(COMMAND_KEY, None)
        self.runner.tick()
        command: MotionCommand | None = self.board.get(COMMAND_KEY, None)
        t2 = time.perf_counter()
        bad_command = None if command is None else non_finite_target(command)
        if command is not None and bad_command is None:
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
        self.failure_reason = self.report_failure()
        if bad_command is not None:
            return self._hold(f"{command.source} asked for a non-finite {bad_command}; holding still", count=False)
        if not np.all(np.isfinite(action)):  # last line: the controller must never send NaN on
            return self._hold(f"the controller produced a non-finite action {action}; holding still", count=False)
        return np.asarray(action, dtype=np.float32)

    def _hold(self, reason: str, count: bool = True) -> np.ndarray:
        """Zero velocities, fingers as last commanded; the controller's memory cleared so the
        next good step starts from rest."""
        if not self._holding:
            self._reason_before_hold = self.failure_reason
        self._holding = True
        self.failure_reason = reason
        self.held_steps += 1
        self.step_count += count
        self.controller.reset()
        n = len(self.kinematics.joint_names)
        action = velocities_to_action(np.zeros(n), 0.0, self.controller.config.action_ranges, self.arms,
                                      self.fingers or None)
        return np.asarray(action, dtype=np.float32)

    def _apply_command(self, command: MotionCommand, q: np.ndarray) -> None:
        for side, f in command.fingers.items():
            self.fingers[side] = f if isinstance(f, (FingerCommand, FingerOpening)) else FingerCommand[str(f).upper()]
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


def non_finite_target(command: MotionCommand) -> str | None:
    """What of ``command`` is not finite (a joint target, a gripper target), or None."""
    if command.joint_target is not None and not np.all(np.isfinite(np.asarray(command.joint_target, float))):
        return "joint target"
    for t in command.gripper_targets or ():
        if not np.all(np.isfinite(np.asarray(t.position, float))):
            return f"{t.side} gripper position"
        if t.rotation is not None and not np.all(np.isfinite(np.asarray(t.rotation, float))):
            return f"{t.side} gripper rotation"
    return None
