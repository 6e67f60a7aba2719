"""Write an :class:`ArticulationSpec` to disk in PartNet-Mobility layout.

Layout: ``<dir>/mobility.urdf`` with a root link ``base`` joined by a fixed joint
(rpy 1.5708 0 -1.5708, as in the real dataset) to the body link, links ``link_0..`` and joints
``joint_0..``, meshes in ``textured_objs/``. The fixed joint's rotation maps PartNet's y-up
frame to the simulator's z-up; we pre-rotate every mesh by its inverse so the object lands in
the same place as when built from the spec directly.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
import trimesh

from .spec import ArticulationSpec, Box, Cylinder, Part, Sphere

PARTNET_BASE_RPY = (1.5708, 0.0, -1.5708)


def _rpy_matrix(r, p, y) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _rpy_of(m: np.ndarray) -> tuple[float, float, float]:
    from scipy.spatial.transform import Rotation

    r, p, y = Rotation.from_matrix(m[:3, :3]).as_euler("xyz")
    return float(r), float(p), float(y)


def part_mesh(part: Part) -> trimesh.Trimesh:
    s = part.shape
    if isinstance(s, Box):
        mesh = trimesh.creation.box(extents=2 * np.asarray(s.half_size))
    elif isinstance(s, Cylinder):
        mesh = trimesh.creation.cylinder(radius=s.radius, height=2 * s.half_length, sections=24)
        mesh.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    elif isinstance(s, Sphere):
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=s.radius)
    else:  # pragma: no cover
        raise TypeError(type(s).__name__)
    mesh.apply_transform(part.pose.matrix())
    return mesh


def export_partnet(spec: ArticulationSpec, out_dir: str | os.PathLike) -> Path:
    """Write ``spec`` to ``out_dir`` and return the path of ``mobility.urdf``."""
    spec.validate()
    out = Path(out_dir)
    (out / "textured_objs").mkdir(parents=True, exist_ok=True)
    # Link frames in the URDF equal the spec's; only the root sits under the PartNet base rotation.
    base_rot = np.eye(4)
    base_rot[:3, :3] = _rpy_matrix(*PARTNET_BASE_RPY)
    root_fix = np.linalg.inv(base_rot)

    # Moving links become link_0.. in spec order; the body (root) takes the last index, as in
    # many real models where the body link is the highest-numbered one.
    n = len(spec.links)
    names = {lk.name: f"link_{i - 1}" for i, lk in enumerate(spec.links) if i > 0}
    names[spec.links[0].name] = f"link_{n - 1}"
    lines = ['<?xml version="1.0"?>', f'<robot name={quoteattr(spec.name)}>', '  <link name="base"/>']
    for li, lk in enumerate(spec.links):
        lines.append(f'  <link name="{names[lk.name]}">')
        for pi, part in enumerate(lk.parts):
            mesh = part_mesh(part)
            if li == 0:
                mesh.apply_transform(root_fix)
            fname = f"{names[lk.name]}-{pi}.obj"
            mesh.export(out / "textured_objs" / fname)
            if part.visual:
                lines.append(f'    <visual name={quoteattr(part.name)}><origin xyz="0 0 0"/>'
                             f'<geometry><mesh filename="textured_objs/{fname}"/></geometry></visual>')
            if part.collision:
                lines.append(f'    <collision name={quoteattr(part.name)}><origin xyz="0 0 0"/>'
                             f'<geometry><mesh filename="textured_objs/{fname}"/></geometry></collision>')
        lines.append('  </link>')
    lines.append('  <joint name="joint_body" type="fixed"><origin rpy="%g %g %g" xyz="0 0 0"/>'
                 '<parent link="base"/><child link="%s"/></joint>' % (*PARTNET_BASE_RPY, names[spec.links[0].name]))
    for ji, j in enumerate(spec.movable_joints() + [j for j in spec.joints if j.type == "fixed"]):
        origin = j.origin.matrix()
        if j.parent == spec.links[0].name:
            origin = root_fix @ origin
        r, p, y = _rpy_of(origin)
        lim = ""
        if j.type in ("revolute", "prismatic"):
            lim = f'<limit lower="{_num(j.lower)}" upper="{_num(j.upper)}" effort="1000" velocity="10"/>'
        lines.append(
            f'  <joint name="joint_{ji}" type="{j.type}"><origin xyz="{_vec(origin[:3, 3])}" rpy="{_vec((r, p, y))}"/>'
            f'<axis xyz="{_vec(j.axis)}"/><parent link="{names[j.parent]}"/>'
            f'<child link="{names[j.child]}"/>{lim}</joint>')
    lines.append('</robot>')
    urdf = out / "mobility.urdf"
    urdf.write_text("\n".join(lines) + "\n")
    (out / "meta.json").write_text(json.dumps({"model_cat": spec.meta.get("category", "unknown"),
                                                "generator": "az_manipulator", **_jsonable(spec.meta)}, indent=1))
    return urdf


def _num(v) -> str:
    return "%.10g" % float(v)


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def _jsonable(d: dict) -> dict:
    return json.loads(json.dumps(d, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o)))
