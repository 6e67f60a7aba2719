"""Build an :class:`ArticulationSpec` into a ManiSkill3 scene."""
from __future__ import annotations

import numpy as np
import sapien
import sapien.physx as physx

from .spec import ArticulationSpec, Box, Cylinder, JointSpec, Part, Pose, Sphere
from ..single import only

# Collision group 2 bit shared by all links of one object: PhysX then skips contacts between
# them (the cabinet contract: "collisions between the cabinet's moving links are ignored").
# Not 29: ManiSkill marks the robot's links with bit 29 for its own disable_self_collisions, so
# an object carrying 29 would never touch the robot. 30 is the robot/ground bit (tasks/base.py).
SELF_COLLISION_BIT = 28


def ignore_self_collisions(art) -> None:
    """Same group-2 bit on every link of ``art``: PhysX skips contacts inside the object."""
    for link in art.get_links():
        link.set_collision_group_bit(group=2, bit_idx=SELF_COLLISION_BIT, bit=1)


def to_sapien(p: Pose) -> sapien.Pose:
    return sapien.Pose(list(p.p), list(p.q))


def _axis_rotation(axis) -> Pose:
    """Rotation taking +x (SAPIEN's joint axis) onto ``axis``."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    x = np.array([1.0, 0.0, 0.0])
    c = float(np.dot(x, a))
    if c > 1 - 1e-9:
        return Pose()
    if c < -1 + 1e-9:
        return Pose(q=(0.0, 0.0, 0.0, 1.0))
    v = np.cross(x, a)
    from .spec import quat_about

    return Pose(q=quat_about(v, float(np.arccos(c))))


def _add_part(link_builder, part: Part, material: physx.PhysxMaterial, density: float) -> None:
    pose = to_sapien(part.pose)
    render_mat = sapien.render.RenderMaterial(base_color=list(part.color))
    s = part.shape
    if isinstance(s, Box):
        if part.collision:
            link_builder.add_box_collision(pose, s.half_size, material=material, density=density)
        if part.visual:
            link_builder.add_box_visual(pose, s.half_size, material=render_mat, name=part.name)
    elif isinstance(s, Cylinder):
        if part.collision:
            link_builder.add_cylinder_collision(pose, s.radius, s.half_length, material=material, density=density)
        if part.visual:
            link_builder.add_cylinder_visual(pose, s.radius, s.half_length, material=render_mat, name=part.name)
    elif isinstance(s, Sphere):
        if part.collision:
            link_builder.add_sphere_collision(pose, s.radius, material=material, density=density)
        if part.visual:
            link_builder.add_sphere_visual(pose, s.radius, material=render_mat, name=part.name)
    else:  # pragma: no cover - the Shape union is closed
        raise TypeError(f"unknown shape {type(s).__name__}")


def joint_frames(j: JointSpec) -> tuple[sapien.Pose, sapien.Pose]:
    """(pose_in_parent, pose_in_child) of a URDF-style joint in SAPIEN's x-axis convention."""
    rot = _axis_rotation(j.axis)
    return to_sapien(j.origin * rot), to_sapien(rot)


def build_articulation(scene, spec: ArticulationSpec, name: str, fix_root: bool,
                       initial_pose: sapien.Pose = sapien.Pose(), ignore_self_collision: bool = True,
                       joint_friction: dict[str, float] | None = None,
                       joint_damping: dict[str, float] | None = None):
    """Build ``spec`` into ``scene`` (a ManiSkillScene) and return the ManiSkill Articulation.

    ``joint_friction`` / ``joint_damping`` map joint names to the per-level values the task draws.
    """
    spec.validate()
    joint_friction = joint_friction or {}
    joint_damping = joint_damping or {}
    builder = scene.create_articulation_builder()
    builder.initial_pose = initial_pose
    materials: dict[float, physx.PhysxMaterial] = {}

    def material(mu: float):
        if mu not in materials:
            materials[mu] = physx.PhysxMaterial(mu, mu, 0.0)
        return materials[mu]

    link_builders = {}
    for lk in spec.links:
        j = spec.joint_of(lk.name)
        parent = link_builders[j.parent] if j is not None else None
        lb = builder.create_link_builder(parent)
        lb.set_name(lk.name)
        for part in lk.parts:
            mu = spec.friction if part.friction is None else part.friction
            _add_part(lb, part, material(mu), spec.density)
        if j is not None:
            pin_parent, pin_child = joint_frames(j)
            jtype = j.type
            limits = [[j.lower, j.upper]] if jtype in ("revolute", "prismatic") else (
                [[-np.inf, np.inf]] if jtype == "continuous" else [])
            lb.set_joint_name(j.name)
            lb.set_joint_properties(jtype, limits, pin_parent, pin_child,
                                    friction=joint_friction.get(j.name, 0.0),
                                    damping=joint_damping.get(j.name, 0.0))
        link_builders[lk.name] = lb
    art = builder.build(name=name, fix_root_link=fix_root)
    for j in art.get_active_joints():  # the builders apply joint damping only, never friction
        only(j).set_friction(joint_friction.get(j.name, 0.0))
    if ignore_self_collision:
        ignore_self_collisions(art)
    return art
