"""How the target link moves with its joint: the world pose it would have at another joint value.

SAPIEN's joint frame (``get_global_pose``) has the joint axis as its x axis; a positive joint
value turns the child about that axis by the right-hand rule (revolute) or slides it along it
(prismatic). Checked against the simulator's own link poses at other joint values: 1e-7 m.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def pose_matrix(pose) -> np.ndarray:
    """4x4 from a ``sapien.Pose``."""
    return np.asarray(pose.to_transformation_matrix(), float)


def joint_displacement(joint_type: str, axis: np.ndarray, anchor: np.ndarray, delta: float) -> np.ndarray:
    """World-frame rigid motion (4x4) that moving the joint by ``delta`` applies to its child."""
    M = np.eye(4)
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    if joint_type == "prismatic":
        M[:3, 3] = axis * delta
        return M
    R = Rotation.from_rotvec(axis * delta).as_matrix()
    M[:3, :3] = R
    M[:3, 3] = anchor - R @ anchor  # rotate about the axis through the anchor
    return M


class LinkMotion:
    """The target link's pose as a function of its joint value, from the live simulator state."""

    def __init__(self, joint, link_entity):
        self.joint = joint  # physx articulation joint
        self.link = link_entity  # physx link component
        self.joint_type = "prismatic" if joint.type == "prismatic" else "revolute"

    def link_pose(self) -> np.ndarray:
        return pose_matrix(self.link.entity_pose)

    def link_pose_at(self, q_now: float, q_new: float) -> np.ndarray:
        """World pose of the link if its joint were at ``q_new`` instead of ``q_now``."""
        G = pose_matrix(self.joint.get_global_pose())
        M = joint_displacement(self.joint_type, G[:3, 0], G[:3, 3], q_new - q_now)
        return M @ self.link_pose()
