"""Put an object into a ManiSkill3 scene: a generated spec, or a PartNet-Mobility folder."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import sapien

from .builder import build_articulation
from .spec import ArticulationSpec


def load_partnet_folder(scene, folder: str | os.PathLike, name: str, scale: float, fix_root: bool,
                        density: float, friction: float):
    """Load ``folder/mobility.urdf`` (the user's own PartNet-Mobility download or an exported model)."""
    urdf = Path(folder) / "mobility.urdf"
    if not urdf.is_file():
        raise FileNotFoundError(f"no mobility.urdf in {folder!s}: expected a PartNet-Mobility model folder")
    loader = scene.create_urdf_loader()
    loader.fix_root_link = fix_root
    loader.scale = scale
    loader.load_multiple_collisions_from_file = True
    loader.set_material(friction, friction, 0.0)
    loader.set_density(density)
    parsed = loader.parse(str(urdf))
    builder = parsed["articulation_builders"][0]
    builder.initial_pose = sapien.Pose()
    return builder.build(name=name)


def collision_bounds(art) -> tuple[np.ndarray, np.ndarray]:
    """World-frame AABB (min, max) of an articulation's collision shapes."""
    from mani_skill.utils.geometry.trimesh_utils import get_component_mesh

    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for link in art.get_links():
        mesh = get_component_mesh(link._objs[0], to_world_frame=True)
        if mesh is not None:
            lo, hi = np.minimum(lo, mesh.bounds[0]), np.maximum(hi, mesh.bounds[1])
    return lo, hi


def handle_links(art, joint_types: tuple[str, ...]) -> list[str]:
    """Movable links of the given joint types carrying a visual whose name contains 'handle'."""
    out = []
    for joint in art.get_active_joints():
        if joint.type[0] not in joint_types:
            continue
        child = joint.child_link  # ManiSkill Link: unprefixed name
        entity = child._objs[0].entity
        names = [s.name for c in entity.components if isinstance(c, sapien.render.RenderBodyComponent)
                 for s in c.render_shapes]
        if any("handle" in n for n in names):
            out.append(child.name)
    return out
