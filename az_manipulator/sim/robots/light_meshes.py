"""Decimated copies of the robot's visual meshes, made once and cached on disk.

Rasterising the robot's 270k visual triangles is two thirds of a point-cloud step on a CPU
renderer, while every policy masks the robot's points out. Quadric decimation (open3d) keeps
the surfaces within about a millimetre at a few thousand triangles per mesh file. Only visual
meshes go through here; collision meshes stay as shipped.

A cached file is named by the source file's content hash, the triangle budget and
:data:`RECIPE`, so a changed source, budget or recipe makes a new file and a fresh machine
makes each file on its first use.
"""
from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

import numpy as np

# Triangles per visual mesh file (a link's whole mesh, all its coloured parts together). At 1000
# the robot's mask points stay within ~0.7 mm of the full meshes' (tests/test_robot_visual.py;
# 2000: 0.3 mm, 500: 1.3 mm, 100: 4 mm) and the robot's 270k triangles become ~16k.
LIGHT_FACES_PER_MESH = 1000
# A coloured part at or below this many triangles is kept whole (small badges, buttons).
KEEP_PART_FACES = 100
# Edges sharper than this stay sharp in the shading normals; smoother ones are blended.
CREASE_ANGLE_DEG = 30.0
# Bump when the decimation recipe changes, so old cache files are not reused.
RECIPE = "o3d-qem-v1"


def file_digest(path: Path) -> str:
    st = Path(path).stat()
    return _digest(str(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=None)
def _digest(path: str, mtime_ns: int, size: int) -> str:  # envs reload the robot at every new model
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()[:12]


def light_mesh_path(src: Path, cache: Path, target_faces: int = LIGHT_FACES_PER_MESH) -> Path:
    """Where the light copy of ``src`` lives in ``cache`` (it may not exist yet)."""
    key = hashlib.sha1(f"{file_digest(src)}:{target_faces}:{KEEP_PART_FACES}:{CREASE_ANGLE_DEG}:{RECIPE}"
                       .encode()).hexdigest()[:12]
    return cache / f"{Path(src).stem}.{key}.f{target_faces}{Path(src).suffix}"


def light_mesh(src: Path, cache: Path, target_faces: int = LIGHT_FACES_PER_MESH) -> Path:
    """Path of the decimated copy of visual mesh ``src`` (``.glb`` or ``.stl``), made if missing."""
    src = Path(src)
    if target_faces < 4:
        raise ValueError(f"target_faces must be at least 4, got {target_faces}")
    if src.suffix.lower() not in (".glb", ".stl"):
        raise ValueError(f"light meshes are made from .glb or .stl files, got {src}")
    out = light_mesh_path(src, cache, target_faces)
    if not out.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f"{out.stem}.tmp{os.getpid()}{out.suffix}")
        tmp.write_bytes(decimated_file_bytes(src, target_faces))
        tmp.replace(out)  # atomic, so parallel workers never read half a file
    return out


def decimated_file_bytes(src: Path, target_faces: int) -> bytes:
    """The file ``src`` with its triangles cut to about ``target_faces`` in total, in its own format.

    A ``.glb`` keeps its node tree and each part's material (the colours are material factors,
    there are no textures); an ``.stl`` takes its colour from the URDF.
    """
    import trimesh

    if src.suffix.lower() == ".stl":
        mesh = trimesh.load(src, force="mesh")
        if len(mesh.faces) <= target_faces:
            return src.read_bytes()
        return decimate(mesh, target_faces).export(file_type="stl")
    scene = trimesh.load(src, force="scene")
    total = sum(len(g.faces) for g in scene.geometry.values())
    if total <= target_faces:
        return src.read_bytes()
    for name, part in list(scene.geometry.items()):
        share = max(KEEP_PART_FACES, round(target_faces * len(part.faces) / total))
        if len(part.faces) > share:
            light = smooth_shaded(decimate(part, share))
            light.visual = trimesh.visual.TextureVisuals(material=part.visual.material)
            scene.geometry[name] = light
    return scene.export(file_type="glb", include_normals=True)


def decimate(mesh, target_faces: int):
    """Quadric-error decimation of ``mesh`` (a trimesh) to at most ``target_faces`` triangles."""
    import open3d as o3d
    import trimesh

    # Glued copies of each vertex (one per face corner for flat shading) would count as open
    # borders and stop the collapse there: weld by position first.
    welded = trimesh.Trimesh(np.asarray(mesh.vertices), np.asarray(mesh.faces), process=True)
    if len(welded.faces) <= target_faces:
        return welded
    o3 = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(welded.vertices),
                                   o3d.utility.Vector3iVector(welded.faces))
    o3 = o3.simplify_quadric_decimation(int(target_faces))
    o3.remove_degenerate_triangles()
    o3.remove_unreferenced_vertices()
    out = trimesh.Trimesh(np.asarray(o3.vertices), np.asarray(o3.triangles), process=True)
    if len(out.faces) == 0:
        raise RuntimeError(f"decimating a {len(welded.faces)}-triangle mesh to {target_faces} left nothing")
    return out


def smooth_shaded(mesh):
    """Vertices split along creases sharper than :data:`CREASE_ANGLE_DEG`, so the normals the
    file carries shade curved parts smoothly and edges crisply."""
    import trimesh

    return trimesh.graph.smooth_shade(mesh, angle=np.radians(CREASE_ANGLE_DEG), facet_minarea=None)
