"""The mobile panda as a Drake MultibodyPlant, for kinematics only.

The URDF comes from mani-skill's installed package directory, found without importing
mani_skill (this is the policy side). Drake gets a stripped copy: no meshes (the wheel
ships ``.glb`` where the URDF names ``.dae``, and kinematics needs no geometry), no mimic
tags (the finger coupling is the simulator's business; the fingers are never IK variables),
and a tiny inertia on links without one.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from az_manipulator.obs_format import ARM_JOINTS, joint_names
from az_manipulator.robot_geometry import start_qpos
from ..cache import cache_root

URDF_NAMES = {"single": "mobile_panda_single_arm.urdf", "dual": "mobile_panda_dual_arm.urdf"}
ROOT_LINK = "root"
SIDES = {"single": ("right",), "dual": ("right", "left")}
# Tags that would make Drake load meshes, couple joints or warn about friction it ignores.
STRIPPED_TAGS = ("visual", "collision", "mimic", "safety_controller", "calibration", "dynamics")


def tcp_link(side: str) -> str:
    return f"{side}_panda_hand_tcp"


def panda_dir() -> Path:
    spec = importlib.util.find_spec("mani_skill")  # locates the package without running it
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError("mani_skill is not installed; its robot URDFs are needed")
    return Path(spec.submodule_search_locations[0]) / "assets" / "robots" / "panda"


def cache_dir() -> Path:
    return cache_root() / "drake"


def strip_urdf(text: str) -> str:
    """A kinematics-only URDF: geometry and mimic tags removed, missing inertias filled in."""
    robot = ET.fromstring(text)
    for parent in list(robot.iter()):
        for child in list(parent):
            if child.tag in STRIPPED_TAGS:
                parent.remove(child)
    for link in robot.findall("link"):
        if link.find("inertial") is None:  # Drake warns on massless links; give them a speck
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "mass", value="0.001")
            ET.SubElement(inertial, "inertia", ixx="1e-6", ixy="0", ixz="0", iyy="1e-6", iyz="0", izz="1e-6")
    return ET.tostring(robot, encoding="unicode")


def drake_urdf(arms: str) -> Path:
    """Path of the stripped URDF for ``arms`` in {'single', 'dual'} (written once, cached)."""
    if arms not in URDF_NAMES:
        raise ValueError(f"arms must be one of {sorted(URDF_NAMES)}, got {arms!r}")
    src = panda_dir() / URDF_NAMES[arms]
    text = src.read_text()
    digest = hashlib.sha1((text + repr(STRIPPED_TAGS)).encode()).hexdigest()[:10]  # new rules, new file
    out = cache_dir() / f"{src.stem}.{digest}.urdf"
    if not out.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(strip_urdf(text))
        tmp.replace(out)  # atomic, so parallel workers never read half a file
    return out


class RobotModel:
    """The plant (built once), one reusable context, and the action-order <-> Drake maps."""

    def __init__(self, arms: str = "single"):
        self.arms = arms
        self.sides = SIDES[arms]
        self.joint_names = list(joint_names(arms))
        self.plant = MultibodyPlant(time_step=0.0)
        Parser(self.plant).AddModels(str(drake_urdf(arms)))
        self.plant.WeldFrames(self.plant.world_frame(), self.plant.GetFrameByName(ROOT_LINK), RigidTransform())
        self.plant.Finalize()
        self.context = self.plant.CreateDefaultContext()
        if self.plant.num_positions() != len(self.joint_names):
            raise RuntimeError(f"Drake plant has {self.plant.num_positions()} positions, "
                               f"expected {len(self.joint_names)} ({arms} arm)")
        # drake_index[i]: where action-order joint i sits in Drake's generalized positions.
        self.drake_index = np.array([self.plant.GetJointByName(n).position_start() for n in self.joint_names])
        lower = self.plant.GetPositionLowerLimits()[self.drake_index]
        upper = self.plant.GetPositionUpperLimits()[self.drake_index]
        self.lower, self.upper = lower, upper  # action order; the yaw joint is +-inf (continuous)
        self.tcp_frames = {s: self.plant.GetFrameByName(tcp_link(s)) for s in self.sides}
        self.panda_urdf_source = panda_dir() / URDF_NAMES[arms]  # the original, for independent checks

    @property
    def nq(self) -> int:
        return len(self.joint_names)

    def index(self, name: str) -> int:
        """Action-order index of joint ``name``."""
        return self.joint_names.index(name)

    def to_drake(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise ValueError(f"joint vector must have shape ({self.nq},), got {q.shape}")
        if not np.all(np.isfinite(q)):  # Drake's SetPositions would abort the whole process
            bad = [self.joint_names[i] for i in np.flatnonzero(~np.isfinite(q))]
            raise ValueError(f"joint vector has non-finite values at {bad}")
        out = np.empty(self.nq)
        out[self.drake_index] = q
        return out

    def from_drake(self, q_drake: np.ndarray) -> np.ndarray:
        return np.asarray(q_drake, dtype=float)[self.drake_index]

    def frame_pose(self, q: np.ndarray, frame_name: str) -> np.ndarray:
        """World pose (4x4) of a named frame at action-order joints ``q``."""
        self.plant.SetPositions(self.context, self.to_drake(q))
        frame = self.plant.GetFrameByName(frame_name)
        return frame.CalcPoseInWorld(self.context).GetAsMatrix4()

    def forward(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """World pose (4x4) of every gripper TCP, keyed by link name."""
        self.plant.SetPositions(self.context, self.to_drake(q))
        return {tcp_link(s): f.CalcPoseInWorld(self.context).GetAsMatrix4() for s, f in self.tcp_frames.items()}

    def start_configuration(self, height: float = 0.5) -> np.ndarray:
        """The episodes' start joints at the origin, yaw 0 (height: 1e-4 cabinets, 0.9 chair, 0.5 bucket)."""
        return start_qpos(self.arms, height_m=height)

    def arm_joint_indices(self, side: str, fingers: bool = False) -> list[int]:
        names = ARM_JOINTS[side] if fingers else ARM_JOINTS[side][:7]
        return [self.index(n) for n in names]
