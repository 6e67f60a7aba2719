"""Collision bounds of objects in a scene, and what an exported folder says of its model."""
from __future__ import annotations

import numpy as np
import sapien
import sapien.physx as physx
from ..single import only


# Exact collision bounds (ManiSkill's trimesh helper builds cylinders along z; SAPIEN's run along x)
def _shape_half_extents(shape, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centre offset, half extents) of a collision shape's AABB, axes rotated by ``rot``."""
    if isinstance(shape, physx.PhysxCollisionShapeBox):
        return np.zeros(3), np.abs(rot) @ np.asarray(shape.half_size)
    if isinstance(shape, physx.PhysxCollisionShapeSphere):
        return np.zeros(3), np.full(3, shape.radius)
    if isinstance(shape, physx.PhysxCollisionShapeCylinder):  # along its local x
        a = rot[:, 0]
        return np.zeros(3), np.abs(a) * shape.half_length + np.sqrt(np.clip(1 - a ** 2, 0, 1)) * shape.radius
    if isinstance(shape, physx.PhysxCollisionShapeCapsule):  # along its local x
        return np.zeros(3), np.abs(rot[:, 0]) * shape.half_length + shape.radius
    if isinstance(shape, (physx.PhysxCollisionShapeConvexMesh, physx.PhysxCollisionShapeTriangleMesh)):
        v = (np.asarray(shape.vertices) * np.asarray(shape.scale)) @ rot.T
        lo, hi = v.min(axis=0), v.max(axis=0)
        return (lo + hi) / 2, (hi - lo) / 2
    raise TypeError(f"unsupported collision shape {type(shape).__name__}")


def _component_bounds(component, frame: sapien.Pose) -> tuple[np.ndarray, np.ndarray]:
    """AABB of a rigid component's collision shapes, expressed in ``frame`` (a pose in the world)."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    to_frame = frame.inv() * component.entity_pose
    for shape in component.get_collision_shapes():
        if isinstance(shape, physx.PhysxCollisionShapePlane):
            continue
        pose = (to_frame * shape.get_local_pose()).to_transformation_matrix()
        offset, half = _shape_half_extents(shape, pose[:3, :3])
        c = pose[:3, 3] + offset
        lo, hi = np.minimum(lo, c - half), np.maximum(hi, c + half)
    return lo, hi


def _physx_link(link):
    return only(link) if hasattr(link, "_objs") else link


def articulation_bounds(art) -> tuple[np.ndarray, np.ndarray]:
    """World AABB of all collision shapes of a ManiSkill articulation."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for link in art.get_links():
        l2, h2 = _component_bounds(_physx_link(link), sapien.Pose())
        lo, hi = np.minimum(lo, l2), np.maximum(hi, h2)
    return lo, hi


def link_world_bounds(link) -> tuple[np.ndarray, np.ndarray]:
    """World AABB of one link's collision shapes."""
    return _component_bounds(_physx_link(link), sapien.Pose())


def link_local_bounds(link) -> tuple[np.ndarray, np.ndarray]:
    """AABB of one link's collision shapes in the link's own frame."""
    pl = _physx_link(link)
    return _component_bounds(pl, pl.entity_pose)


def read_folder_meta(folder) -> dict:
    """Generator facts that ``export_partnet`` writes next to the URDF (empty for real PartNet)."""
    import json
    from pathlib import Path

    path = Path(folder) / "meta.json"
    try:
        meta = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return meta if meta.get("generator") == "az_manipulator" else {}
