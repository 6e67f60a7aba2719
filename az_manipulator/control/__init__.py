"""Joint targets -> normalized action: PID and low-pass per joint group, frame and range mapping."""
from az_manipulator.control.action import ActionRanges, FingerCommand, velocities_to_action
from az_manipulator.control.filters import LowPassFilter
from az_manipulator.control.joint_controller import JointController
from az_manipulator.control.pid import PID
from az_manipulator.control.settings import ControlConfig, PIDGains

__all__ = ["PID", "LowPassFilter", "ActionRanges", "FingerCommand", "velocities_to_action",
           "JointController", "ControlConfig", "PIDGains"]
