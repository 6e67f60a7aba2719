"""Typed control parameters; ``configs/control_default.yaml`` is their one source."""
from __future__ import annotations

from dataclasses import dataclass

from az_manipulator.config import load_config


@dataclass
class PIDGains:
    kp: float | list
    ki: float | list
    kd: float | list


@dataclass
class GroupGains:
    base_translation: PIDGains
    height: PIDGains
    arm: PIDGains
    base_rotation: PIDGains


@dataclass
class LowPassConfig:
    enabled: bool
    fs_hz: float
    fc_hz: float


@dataclass
class ActionRanges:
    """Physical value of action +1 for each kind of joint."""
    base_xy_m_s: float
    base_yaw_rad_s: float
    height_m_s: float
    arm_rad_s: float
    finger_m: float


@dataclass
class ControlConfig:
    dt_s: float
    gains_act_on: str  # "velocity" or "normalized_action"
    pid: GroupGains
    low_pass: LowPassConfig
    action_ranges: ActionRanges

    @classmethod
    def load(cls, name: str = "control_default") -> "ControlConfig":
        cfg = load_config(cls, name)
        if cfg.gains_act_on not in ("velocity", "normalized_action"):
            raise ValueError(f"gains_act_on must be 'velocity' or 'normalized_action', got {cfg.gains_act_on!r}")
        return cfg
