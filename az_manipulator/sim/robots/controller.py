"""The challenge's controller for the mobile panda, one normalized action vector for all joints.

Per env step (20 Hz) the action is held; the joint controllers tick at 100 Hz, each tick
low-pass filtering the targets (40 Hz cut-off) and rotating the base's robot-frame velocity
into the world by the current yaw. Gravity and Coriolis forces are compensated at every
physics step. Works on the CPU simulator's single articulation with numpy for speed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from mani_skill.agents.controllers.base_controller import BaseController, ControllerConfig

from .. import contract as C
from ..single import only


def lowpass_alpha(cutoff_hz: float, sample_hz: float) -> float:
    """Smoothing factor of a first-order (RC) low-pass filter sampled at ``sample_hz``."""
    dt = 1.0 / sample_hz
    rc = 1.0 / (2 * np.pi * cutoff_hz)
    return dt / (rc + dt)


def joint_offsets(joint_names: list[str]) -> np.ndarray:
    """Physical target of action 0: the middle of each range (non-zero only for fingers)."""
    mid = (C.FINGER_POS_RANGE[0] + C.FINGER_POS_RANGE[1]) / 2
    return np.array([mid if "finger" in n else 0.0 for n in joint_names])


def joint_scales(joint_names: list[str]) -> np.ndarray:
    """Per-joint factor from the normalized action in [-1, 1] to the physical target."""
    scale = []
    for n in joint_names:
        if n in ("root_x_axis_joint", "root_y_axis_joint"):
            scale.append(C.BASE_LIN_VEL)
        elif n == "root_z_rotation_joint":
            scale.append(C.BASE_YAW_RATE)
        elif n == "linear_actuator_height":
            scale.append(C.HEIGHT_VEL)
        elif "finger" in n:
            scale.append((C.FINGER_POS_RANGE[1] - C.FINGER_POS_RANGE[0]) / 2)
        else:
            scale.append(C.ARM_JOINT_VEL)
    return np.asarray(scale, dtype=np.float64)


class ChallengeController(BaseController):
    config: "ChallengeControllerConfig"
    sets_target_qpos = True
    sets_target_qvel = True

    def _initialize_action_space(self):
        n = len(self.joints)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)

    def _initialize_joints(self):
        super()._initialize_joints()
        names = list(self.config.joint_names)
        self._names = names
        self._scale = joint_scales(names)
        self._offset = joint_offsets(names)
        self._is_finger = np.array(["finger" in n for n in names])
        self._art = only(self.articulation)
        self._pjoints = [only(j) for j in self.joints]
        active = [j.name for j in self.articulation.get_active_joints()]  # unprefixed names, physx order
        self._qidx = np.array([active.index(n) for n in names])
        self._ix, self._iy, self._iyaw = (names.index(n) for n in
                                          ("root_x_axis_joint", "root_y_axis_joint", "root_z_rotation_joint"))
        self._alpha = lowpass_alpha(C.LOWPASS_CUTOFF_HZ, C.CONTROL_TICK_FREQ)
        self._target = np.zeros(len(names))
        self._filtered = np.zeros(len(names))
        self._substep = 0

    def set_drive_property(self):
        for name, j in zip(self._names, self._pjoints):
            if "finger" in name:
                j.set_drive_properties(C.FINGER_STIFFNESS, C.FINGER_DAMPING, C.FINGER_FORCE_LIMIT, "force")
            elif name.startswith("root_") or name == "linear_actuator_height":
                j.set_drive_properties(0.0, C.BASE_DAMPING, 1e10, "force")
            else:
                j.set_drive_properties(0.0, C.ARM_DAMPING, 1e10, "force")
            j.set_friction(0.0)

    def reset(self):
        qpos = self._art.get_qpos()[self._qidx]
        self._target = np.where(self._is_finger, qpos, 0.0)
        self._filtered = self._target.copy()
        self._substep = 0
        self._apply(self._filtered)

    def set_action(self, action):
        a = np.asarray(action.cpu().numpy() if hasattr(action, "cpu") else action, dtype=np.float64).reshape(-1)
        a = np.clip(a, -1.0, 1.0)
        self._target = self._offset + a * self._scale
        self._substep = 0

    def _apply(self, values: np.ndarray):
        v = values.copy()
        yaw = self._art.get_qpos()[self._qidx[self._iyaw]]
        c, s = np.cos(yaw), np.sin(yaw)
        vx, vy = values[self._ix], values[self._iy]
        v[self._ix], v[self._iy] = c * vx - s * vy, s * vx + c * vy  # robot frame -> world
        for k, j in enumerate(self._pjoints):
            if self._is_finger[k]:
                j.set_drive_target(v[k])
            else:
                j.set_drive_velocity_target(v[k])

    def before_simulation_step(self):
        ticks_every = C.SIM_FREQ // C.CONTROL_TICK_FREQ
        if self._substep % ticks_every == 0:
            self._filtered = self._alpha * self._target + (1 - self._alpha) * self._filtered
            self._apply(self._filtered)
        self._substep += 1
        # ManiSkill disables gravity on the robot links (its gravity compensation); add Coriolis and
        # centrifugal compensation on top, as the original controller did.
        self._art.set_qf(self._art.compute_passive_force(gravity=False, coriolis_and_centrifugal=True))


@dataclass
class ChallengeControllerConfig(ControllerConfig):
    normalize_action: bool = False
    controller_cls = ChallengeController
