"""Real PartNet-Mobility models: what the URDF says, and a faithful build into a scene.

A model folder holds ``mobility.urdf`` (the raw dataset, or our own export) or
``mobility_cvx.urdf`` (ManiSkill3's download, whose collision meshes are already convex parts;
preferred when both exist). Targets are read from the URDF's visual names, so they are the same
with and without rendering (SAPIEN drops visuals when nothing renders). Raw collision meshes
are decomposed with CoACD (:mod:`.decomposition`); a model whose textures are missing loads
untextured, with a warning, instead of crashing the first render.
"""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import sys
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from ...cache import cache_root
from .decomposition import decompose_all

URDF_NAMES = ("mobility_cvx.urdf", "mobility.urdf")  # preference order
HANDLE_WORD = "handle"  # PartNet's semantic name of a handle visual ("handle-27")
# URDF joint types that move a door / a drawer
DOOR_JOINTS = ("revolute",)
DRAWER_JOINTS = ("prismatic",)


class ModelError(ValueError):
    """A model folder that cannot serve the task; the message says what it has."""

    is_object_error = True  # the evaluator records the message as the episode's reason


class NoTargetError(ModelError):
    pass


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    lower: float | None
    upper: float | None


@dataclass(frozen=True)
class UrdfModel:
    """The parts of a URDF the tasks need, read without the simulator."""

    urdf: Path
    visuals: dict  # link name -> tuple of its visuals' names
    joints: tuple  # UrdfJoint, file order

    @property
    def folder(self) -> Path:
        return self.urdf.parent

    @property
    def is_decomposed(self) -> bool:
        """ManiSkill3's ``mobility_cvx.urdf``: collision meshes already split into convex parts."""
        return self.urdf.name == "mobility_cvx.urdf"

    def handle_targets(self, joint_types: tuple[str, ...]) -> list[str]:
        """Links moved by a joint of ``joint_types`` that carry a visual named 'handle...' of
        their own (as the original: a handle is a visual part of the door or drawer link)."""
        return [j.child for j in self.joints
                if j.type in joint_types and any(HANDLE_WORD in n for n in self.visuals.get(j.child, ()))]

    def describe(self) -> str:
        """Links with the joint that moves each and their visuals' names, for error messages."""
        moved_by = {j.child: j for j in self.joints}
        parts = []
        for link, names in self.visuals.items():
            j = moved_by.get(link)
            kinds = sorted({re.sub(r"-\d+$", "", n) for n in names if n})
            parts.append(f"{link} ({j.type if j else 'root'}{'' if not j else ' ' + j.name}): "
                         f"[{', '.join(kinds) or 'no visuals'}]")
        return "; ".join(parts)


def find_urdf(folder: str | os.PathLike) -> Path:
    """The model's URDF: ``mobility_cvx.urdf`` if present, else ``mobility.urdf``."""
    folder = Path(folder)
    for name in URDF_NAMES:
        if (folder / name).is_file():
            return folder / name
    raise FileNotFoundError(f"no {' or '.join(URDF_NAMES)} in {folder}: expected a PartNet-Mobility model folder")


def is_model_folder(folder: Path) -> bool:
    return any((folder / name).is_file() for name in URDF_NAMES)


@lru_cache(maxsize=256)
def _read_urdf_cached(path: str, mtime: float) -> UrdfModel:
    root = ET.parse(path).getroot()
    visuals = {lk.get("name"): tuple(v.get("name") or "" for v in lk.findall("visual")) for lk in root.findall("link")}
    joints = []
    for j in root.findall("joint"):
        lim = j.find("limit")
        lower = float(lim.get("lower")) if lim is not None and lim.get("lower") is not None else None
        upper = float(lim.get("upper")) if lim is not None and lim.get("upper") is not None else None
        joints.append(UrdfJoint(j.get("name"), j.get("type"), j.find("parent").get("link"),
                                j.find("child").get("link"), lower, upper))
    return UrdfModel(Path(path), visuals, tuple(joints))


def read_urdf(path_or_folder: str | os.PathLike) -> UrdfModel:
    p = Path(path_or_folder)
    urdf = find_urdf(p) if p.is_dir() else p
    try:
        return _read_urdf_cached(str(urdf.resolve()), urdf.stat().st_mtime)
    except ET.ParseError as err:
        raise ModelError(f"{urdf} is not a readable URDF: {err}") from None


def require_targets(model: UrdfModel, joint_types: tuple[str, ...], what: str) -> list[str]:
    """The model's targets, or a :class:`NoTargetError` naming what the model has instead."""
    targets = model.handle_targets(joint_types)
    if not targets:
        raise NoTargetError(f"model {model.folder.name} ({model.folder}) has no {what}: no link moved by a "
                            f"{'/'.join(joint_types)} joint carries a visual named '{HANDLE_WORD}'. "
                            f"Its links: {model.describe()}")
    return targets


# ---------------------------------------------------------------------------- building
def build_model(scene, model: UrdfModel, name: str, scale: float, fix_root: bool, density: float,
                friction: float, progress=None):
    """Build ``model`` into a ManiSkill3 scene at the origin (the caller places it)."""
    loader = scene.create_urdf_loader()
    loader.fix_root_link = fix_root
    loader.scale = scale
    loader.load_multiple_collisions_from_file = True  # one hull per connected component
    loader.set_material(friction, friction, 0.0)
    loader.set_density(density)
    parsed = loader.parse(str(model.urdf))
    builder = parsed["articulation_builders"][0]
    links = builder.link_builders
    if not model.is_decomposed:
        _use_decomposed_collisions(links, scale, progress)
    _drop_missing_textures(links, model)
    import sapien

    builder.initial_pose = sapien.Pose()
    return builder.build(name=name)


def _use_decomposed_collisions(link_builders, scale: float, progress=None) -> None:
    records = [r for lb in link_builders for r in lb.collision_records
               if r.type in ("convex_mesh", "multiple_convex_meshes") and r.filename]
    hulls = decompose_all([r.filename for r in records], scale, progress=progress)
    for r in records:
        path = hulls.get(str(r.filename))
        if path is not None:
            r.filename, r.type, r.decomposition = str(path), "multiple_convex_meshes", "none"


_MAP_LINE = re.compile(r"^\s*(map_\w+|bump|disp|decal|refl)\s+(.+?)\s*$")


def _missing_textures(mtl: Path) -> list[str]:
    missing = []
    for line in mtl.read_text(errors="replace").splitlines():
        m = _MAP_LINE.match(line)
        if m and not (mtl.parent / m.group(2).split()[-1]).is_file():
            missing.append(m.group(2).split()[-1])
    return missing


def _mtl_files(obj: Path) -> list[Path]:
    out = []
    with obj.open(errors="replace") as f:
        for line in f:
            if line.startswith("mtllib"):
                out.append(obj.parent / line.split(None, 1)[1].strip())
    return out


def _untextured_copy(obj: Path) -> Path:
    """A copy of ``obj`` beside copies of its .mtl files without texture maps (cached)."""
    key = hashlib.sha256(str(obj.resolve()).encode() + obj.read_bytes()).hexdigest()[:24]
    folder = cache_root() / "untextured" / key
    target = folder / obj.name
    if not target.is_file():
        tmp = folder.with_name(folder.name + f".{os.getpid()}.tmp")
        tmp.mkdir(parents=True, exist_ok=True)
        for mtl in _mtl_files(obj):
            if mtl.is_file():
                kept = [ln for ln in mtl.read_text(errors="replace").splitlines() if not _MAP_LINE.match(ln)]
                (tmp / mtl.name).write_text("\n".join(kept) + "\n")
        shutil.copyfile(obj, tmp / obj.name)
        try:
            tmp.rename(folder)
        except OSError:  # another process made it first
            shutil.rmtree(tmp, ignore_errors=True)
    return target


def _drop_missing_textures(link_builders, model: UrdfModel) -> None:
    missing: set[str] = set()
    for lb in link_builders:
        for r in lb.visual_records:
            if r.type != "file" or not r.filename.endswith(".obj") or not Path(r.filename).is_file():
                continue
            gone = [t for mtl in _mtl_files(Path(r.filename)) if mtl.is_file() for t in _missing_textures(mtl)]
            if gone:
                missing.update(gone)
                r.filename = str(_untextured_copy(Path(r.filename)))
    if missing:
        example = sorted(missing)[0]
        warnings.warn(f"model {model.folder.name}: {len(missing)} texture file(s) missing (e.g. {example}); "
                      "loading it untextured", stacklevel=3)


def print_progress(done: int, total: int, name: str) -> None:
    """Progress of a first-time decomposition on stderr (it can take minutes)."""
    print(f"\rdecomposing collision meshes with CoACD: {done}/{total} ({name})", end="\n" if done == total else "",
          file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------- ground truth from the URDF
FRONT_WORDS = ("drawer_front", "door")  # visual names of a drawer's front / a door's panel ("door_frame-13")
# Depth of the front board: what lies within this of the front's outermost face (our fronts are
# under 2.5 cm thick; some real 'drawer_front' parts are the whole drawer box).
FRONT_SLAB_M = 0.03


@dataclass(frozen=True)
class UrdfVisual:
    """One visual of a link as the URDF gives it (URDF units, before the model's scale)."""

    name: str
    geometry: str  # mesh | box | cylinder | sphere
    origin: tuple  # 4x4 (nested tuples): link frame <- visual frame
    mesh: Path | None = None  # absolute path of the mesh file
    size: tuple = ()  # mesh scale (3), box size (3), cylinder (radius, length) or sphere (radius,)


def _origin_matrix(elem):
    import numpy as np
    from scipy.spatial.transform import Rotation

    m = np.eye(4)
    if elem is not None:
        m[:3, :3] = Rotation.from_euler("xyz", _floats(elem.get("rpy"), 3, 0.0)).as_matrix()  # URDF: fixed axes
        m[:3, 3] = _floats(elem.get("xyz"), 3, 0.0)
    return m


def _floats(text, n: int, default: float) -> list[float]:
    return [float(v) for v in text.split()] if text else [default] * n


def link_visuals(model: UrdfModel, link: str) -> list[UrdfVisual]:
    """The visuals of ``link`` with their geometry, in file order."""
    root = ET.parse(model.urdf).getroot()
    found = [lk for lk in root.findall("link") if lk.get("name") == link]
    if not found:
        raise ModelError(f"model {model.folder.name} has no link {link!r}; its links: {list(model.visuals)}")
    out = []
    for v in found[0].findall("visual"):
        geom = v.find("geometry")
        shape = next(iter(geom), None) if geom is not None else None
        if shape is None:
            raise ModelError(f"{model.urdf}: visual {v.get('name')!r} of {link} has no geometry")
        origin = tuple(map(tuple, _origin_matrix(v.find("origin"))))
        if shape.tag == "mesh":
            out.append(UrdfVisual(v.get("name") or "", "mesh", origin, (model.folder / shape.get("filename")).resolve(),
                                  tuple(_floats(shape.get("scale"), 3, 1.0))))
        elif shape.tag == "box":
            out.append(UrdfVisual(v.get("name") or "", "box", origin, None, tuple(_floats(shape.get("size"), 3, 0.0))))
        elif shape.tag == "cylinder":
            out.append(UrdfVisual(v.get("name") or "", "cylinder", origin, None,
                                  (float(shape.get("radius")), float(shape.get("length")))))
        elif shape.tag == "sphere":
            out.append(UrdfVisual(v.get("name") or "", "sphere", origin, None, (float(shape.get("radius")),)))
        else:
            raise ModelError(f"{model.urdf}: visual {v.get('name')!r} of {link} has unsupported geometry <{shape.tag}>")
    return out


def visual_mesh(visual: UrdfVisual, scale: float):
    """``visual`` as a trimesh in its link's frame, the model's ``scale`` applied (as SAPIEN's
    URDF loader applies it: to the mesh and to the visual's origin alike)."""
    import numpy as np
    import trimesh

    if visual.geometry == "mesh":
        if not visual.mesh.is_file():
            raise ModelError(f"visual {visual.name!r}: mesh file {visual.mesh} is missing")
        mesh = trimesh.load(visual.mesh, force="mesh", skip_materials=True, process=False)
        mesh.apply_scale(visual.size)
    elif visual.geometry == "box":
        mesh = trimesh.creation.box(extents=visual.size)
    elif visual.geometry == "cylinder":  # URDF cylinders run along their z axis, as trimesh's
        mesh = trimesh.creation.cylinder(radius=visual.size[0], height=visual.size[1], sections=24)
    else:
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=visual.size[0])
    mesh.apply_transform(np.asarray(visual.origin))
    mesh.apply_scale(scale)
    return mesh


@dataclass(frozen=True)
class HandleTruth:
    """Where a door's / drawer's handle is, in the target link's frame (metres, model scale
    applied): what the procedural generator's spec gives for our own models."""

    link: str
    handle_names: tuple  # the visuals taken as the handle
    centroid: object  # (3,) handle parts' centroid (volume-weighted if all are closed, else by area)
    surface: object  # (n, 3) points sampled on the handle parts' surfaces
    bounds: object  # (2, 3) lower and upper corner of the handle parts' box
    front_centre: object  # (3,) centre of the front board's box
    front_from: str  # which visuals gave the front centre


def handle_truth(model: UrdfModel, link: str, scale: float, samples: int = 256, seed: int = 0,
                 front_normal=None) -> HandleTruth:
    """The handle of ``link`` from the URDF: its visuals named 'handle...' are the handle (the
    same names the env's targets and handle mask use). The front centre comes from the visuals
    named like a drawer's front or a door (``FRONT_WORDS``); a door link named otherwise (a
    microwave's 'glass') is its panel, so its other non-handle visuals stand in; a link with
    nothing but its handle falls back on the handle's centroid. Given the front's outward
    ``front_normal`` (link frame), only the board at the front's outer face counts
    (``FRONT_SLAB_M`` deep), else the whole front's box."""
    import numpy as np
    import trimesh

    visuals = link_visuals(model, link)
    handle = [v for v in visuals if HANDLE_WORD in v.name]
    if not handle:
        raise NoTargetError(f"model {model.folder.name}: link {link} has no visual named '{HANDLE_WORD}'; "
                            f"its visuals: {[v.name for v in visuals]}")
    meshes = [visual_mesh(v, scale) for v in handle]
    if all(m.is_watertight and m.volume > 0 for m in meshes):
        weights, centres = np.array([m.volume for m in meshes]), np.array([m.center_mass for m in meshes])
    else:  # raw PartNet parts are open surfaces: no volume to weigh by
        weights, centres = np.array([m.area for m in meshes]), np.array([m.centroid for m in meshes])
    centroid = (weights[:, None] * centres).sum(0) / weights.sum()
    merged = trimesh.util.concatenate(meshes)
    surface, _ = trimesh.sample.sample_surface(merged, samples, seed=seed)
    others = [v for v in visuals if HANDLE_WORD not in v.name]
    front = [v for v in others if any(v.name.startswith(w) for w in FRONT_WORDS)]
    source = front or others
    if source:
        pts = np.asarray(trimesh.util.concatenate([visual_mesh(v, scale) for v in source]).vertices)
        if front_normal is not None:
            depth = pts @ (np.asarray(front_normal, float) / np.linalg.norm(front_normal))
            pts = pts[depth >= depth.max() - FRONT_SLAB_M]
        front_centre, front_from = (pts.min(0) + pts.max(0)) / 2, ", ".join(v.name for v in source)
    else:
        front_centre, front_from = centroid.copy(), "handle centroid (the link has no other visual)"
    return HandleTruth(link, tuple(v.name for v in handle), centroid, np.asarray(surface), np.asarray(merged.bounds),
                       front_centre, front_from)
