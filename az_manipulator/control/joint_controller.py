"""(q_current, q_target) -> normalized action: one PID per joint group, then a low-pass filter."""
from __future__ import annotations

import numpy as np

from az_manipulator.control.action import (FingerCommand, FingerOpening, finger_indices, sides_of, velocities_to_action,
                                           velocity_ranges)
from az_manipulator.control.filters import LowPassFilter
from az_manipulator.control.pid import PID
from az_manipulator.control.settings import ControlConfig, PIDGains
from az_manipulator.obs_format import ARM_JOINTS, joint_names
from az_manipulator.planar import wrap_angle
from az_manipulator.robot_geometry import BASE_YAW


class JointController:
    """Tracks joint targets in action order (base x, y world frame; yaw; height; arm joints).

    Groups and their PIDs: ``base_translation`` (x, y), ``base_rotation`` (yaw, error wrapped to
    [-pi, pi]), ``height``, and ``arm_<side>`` per arm; each holds its own state.
    """

    def __init__(self, arms: str = "single", config: ControlConfig | None = None):
        self.arms = arms
        self.config = config or ControlConfig.load()
        names = joint_names(arms)
        self.n = len(names)
        self.groups: dict[str, list[int]] = {"base_translation": [0, 1], "base_rotation": [2], "height": [3]}
        for s in sides_of(arms):
            self.groups[f"arm_{s}"] = [names.index(n) for n in ARM_JOINTS[s][:7]]
        self._finger_idx = [i for idx in finger_indices(arms).values() for i in idx]
        self._vel_range = velocity_ranges(arms, self.config.action_ranges)
        normalized = self.config.gains_act_on == "normalized_action"
        # PID output limits: the action range, in whichever unit the gains produce.
        self._out_scale = {g: (1.0 if not normalized else self._vel_range[idx]) for g, idx in self.groups.items()}
        self.pids = {g: self._make_pid(g, idx, normalized) for g, idx in self.groups.items()}
        lp = self.config.low_pass
        self.filter = LowPassFilter(lp.fs_hz, lp.fc_hz, initial=np.zeros(self.n)) if lp.enabled else None

    def _gains(self, group: str) -> PIDGains:
        return getattr(self.config.pid, "arm" if group.startswith("arm_") else group)

    def _make_pid(self, group: str, idx: list[int], normalized: bool) -> PID:
        g = self._gains(group)
        limit = np.ones(len(idx)) if normalized else self._vel_range[idx]
        return PID(g.kp, g.ki, g.kd, dt=self.config.dt_s, output_limits=(-limit, limit), size=len(idx))

    def reset(self) -> None:
        for pid in self.pids.values():
            pid.reset()
        if self.filter is not None:
            self.filter.reset()

    def errors(self, q_current: np.ndarray, q_target: np.ndarray) -> np.ndarray:
        """Target minus current, in action order; yaw the short way round."""
        e = np.asarray(q_target, float) - np.asarray(q_current, float)
        e[BASE_YAW] = wrap_angle(e[BASE_YAW])
        e[self._finger_idx] = 0.0
        return e

    def velocities(self, q_current: np.ndarray, q_target: np.ndarray) -> np.ndarray:
        """Desired joint velocities (m/s, rad/s; base x/y in the world frame), filtered."""
        q_current, q_target = np.asarray(q_current, float), np.asarray(q_target, float)
        if q_current.shape != (self.n,) or q_target.shape != (self.n,):
            raise ValueError(f"joint vectors must have shape ({self.n},)")
        e = self.errors(q_current, q_target)
        qdot = np.zeros(self.n)
        for g, idx in self.groups.items():
            qdot[idx] = self.pids[g].step(e[idx]) * self._out_scale[g]
        return self.filter.step(qdot) if self.filter is not None else qdot

    def step(self, q_current: np.ndarray, q_target: np.ndarray,
             fingers: dict[str, FingerCommand | FingerOpening] | None = None) -> np.ndarray:
        """The normalized action (13 or 22 values in [-1, 1]) for one policy step."""
        qdot = self.velocities(q_current, q_target)
        return velocities_to_action(qdot, float(np.asarray(q_current)[BASE_YAW]), self.config.action_ranges, self.arms,
                                    fingers)
