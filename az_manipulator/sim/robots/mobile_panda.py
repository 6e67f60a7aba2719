"""ManiSkill3 agents for the challenge's mobile panda, single (13 DOF) and dual arm (22 DOF)."""
from __future__ import annotations

import numpy as np
import sapien
from scipy.spatial.transform import Rotation

from mani_skill.agents.base_agent import BaseAgent
from mani_skill.agents.registration import register_agent

from .. import contract as C
from .controller import ChallengeControllerConfig
from .urdf import check_robot_visual, robot_urdf

from ...obs_format import SINGLE_ARM_JOINTS, DUAL_ARM_JOINTS
from ...robot_geometry import start_qpos

CAMERA_MOUNT_LINK = "mobile_base"  # after the yaw joint, below the height actuator


def camera_local_pose(mount_height: float, yaw: float) -> sapien.Pose:
    # SAPIEN camera frame: x forward, y left, z up; pitch down = positive rotation about y.
    q = Rotation.from_euler("ZY", [yaw, C.CAMERA_PITCH_DOWN]).as_quat()  # xyzw; intrinsic: yaw about z, then pitch about the new y
    return sapien.Pose([0.0, 0.0, mount_height], [q[3], q[0], q[1], q[2]])


def finger_material_config(sides) -> dict:
    links = {}
    for side in sides:
        for f in ("leftfinger", "rightfinger"):
            links[f"{side}_panda_{f}"] = dict(material="finger", patch_radius=0.1, min_patch_radius=0.1)
    return dict(_materials=dict(finger=dict(static_friction=C.FINGER_FRICTION, dynamic_friction=C.FINGER_FRICTION,
                                            restitution=0.0)), link=links)


class _MobilePanda(BaseAgent):
    arms = "single"
    visual = "full"  # which visual meshes, in ROBOT_VISUALS
    joint_names: list[str] = SINGLE_ARM_JOINTS
    fix_root_link = True
    # The URDF's body and arm meshes overlap at rest; with self-collision on, the first step
    # throws the arm and height actuator around. The original robot ignored self-collisions too.
    disable_self_collisions = True

    def __init__(self, *args, **kwargs):
        self.urdf_path = str(robot_urdf(self.arms, self.visual))
        self.urdf_config = finger_material_config(["right"] if self.arms == "single" else ["right", "left"])
        super().__init__(*args, **kwargs)

    @property
    def _controller_configs(self):
        return dict(challenge=ChallengeControllerConfig(joint_names=list(self.joint_names)))

    @property
    def _sensor_configs(self):
        # The task owns the cameras (per-task mount height, camera_size); agent cameras with the
        # same uids would override them.
        return []

    def start_qpos(self, base_xy, base_yaw: float, height: float) -> np.ndarray:
        """Joint vector in ``joint_names`` order for the contract's start pose."""
        return start_qpos(self.arms, (base_xy[0], base_xy[1], base_yaw), height)


@register_agent()
class MobilePandaSingleArm(_MobilePanda):
    uid = "ms1_mobile_panda_single_arm"
    arms = "single"
    joint_names = SINGLE_ARM_JOINTS


@register_agent()
class MobilePandaDualArm(_MobilePanda):
    uid = "ms1_mobile_panda_dual_arm"
    arms = "dual"
    joint_names = DUAL_ARM_JOINTS


# ManiSkill builds the agent from its registered class alone, so each visual is its own uid.
@register_agent()
class MobilePandaSingleArmLight(MobilePandaSingleArm):
    uid = "ms1_mobile_panda_single_arm_light"
    visual = "light"


@register_agent()
class MobilePandaDualArmLight(MobilePandaDualArm):
    uid = "ms1_mobile_panda_dual_arm_light"
    visual = "light"


def agent_uid(arms: str, robot_visual: str) -> str:
    """Registered agent uid of the mobile panda with ``arms`` and ``robot_visual`` meshes."""
    check_robot_visual(robot_visual)
    agents = {("single", "full"): MobilePandaSingleArm, ("dual", "full"): MobilePandaDualArm,
              ("single", "light"): MobilePandaSingleArmLight, ("dual", "light"): MobilePandaDualArmLight}
    if (arms, robot_visual) not in agents:
        raise ValueError(f"arms must be 'single' or 'dual', got {arms!r}")
    return agents[arms, robot_visual].uid
