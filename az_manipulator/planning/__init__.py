"""Drake kinematics of the mobile panda: FK of the gripper TCPs and whole-body IK."""
from az_manipulator.planning.ik import GripperTarget, IKConfig, IKResult, RobotKinematics
from az_manipulator.planning.robot_model import RobotModel, tcp_link

__all__ = ["RobotKinematics", "GripperTarget", "IKResult", "IKConfig", "RobotModel", "tcp_link"]
