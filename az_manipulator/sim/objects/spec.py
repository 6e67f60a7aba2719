"""A simulator-free description of an articulated object.

Procedural generators (cabinets, chairs, buckets) produce an :class:`ArticulationSpec`; the same
spec is built into a ManiSkill3 scene (``builder.py``) or written to disk in PartNet-Mobility
layout (``export.py``). Units: metres, radians, kg/m^3. Poses are (position xyz, quaternion wxyz),
SAPIEN's convention.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Sequence

import numpy as np

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]  # w, x, y, z
IDENTITY_Q: Quat = (1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Pose:
    p: Vec3 = (0.0, 0.0, 0.0)
    q: Quat = IDENTITY_Q

    def matrix(self) -> np.ndarray:
        w, x, y, z = self.q
        m = np.eye(4)
        m[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
        m[:3, 3] = self.p
        return m

    @staticmethod
    def from_matrix(m: np.ndarray) -> "Pose":
        from scipy.spatial.transform import Rotation

        x, y, z, w = Rotation.from_matrix(m[:3, :3]).as_quat()
        return Pose(tuple(float(v) for v in m[:3, 3]), (float(w), float(x), float(y), float(z)))

    def __mul__(self, other: "Pose") -> "Pose":
        return Pose.from_matrix(self.matrix() @ other.matrix())


def quat_about(axis: Sequence[float], angle: float) -> Quat:
    """Quaternion (wxyz) of a rotation by ``angle`` rad about ``axis``."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    s = np.sin(angle / 2)
    return (float(np.cos(angle / 2)), float(a[0] * s), float(a[1] * s), float(a[2] * s))


@dataclass(frozen=True)
class Box:
    half_size: Vec3


@dataclass(frozen=True)
class Cylinder:
    """Cylinder along the local x axis (SAPIEN's convention)."""

    radius: float
    half_length: float


@dataclass(frozen=True)
class Sphere:
    radius: float


Shape = Box | Cylinder | Sphere


@dataclass(frozen=True)
class Part:
    """One primitive of a link: a visual, a collision, or both (the usual case).

    ``name`` is the visual's name: PartNet-Mobility semantics live in it (``handle``, ``wheel``...).
    """

    name: str
    shape: Shape
    pose: Pose = Pose()
    color: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)
    collision: bool = True
    visual: bool = True
    friction: float | None = None  # None: the object's surface friction


JointType = Literal["fixed", "revolute", "prismatic", "continuous"]


@dataclass
class LinkSpec:
    name: str
    parts: list[Part] = field(default_factory=list)


@dataclass
class JointSpec:
    """Joint between ``parent`` and ``child``; the child link frame sits at ``origin`` in the
    parent frame (URDF convention). ``axis`` is expressed in the child frame."""

    name: str
    type: JointType
    parent: str
    child: str
    origin: Pose = Pose()
    axis: Vec3 = (1.0, 0.0, 0.0)
    lower: float = 0.0
    upper: float = 0.0


@dataclass
class ArticulationSpec:
    """A whole object. The first link is the root.

    ``density`` and ``friction`` are the object's defaults (the tasks' contract sets them);
    ``meta`` carries generator facts such as the category and which links are task targets.
    """

    name: str
    links: list[LinkSpec]
    joints: list[JointSpec]
    density: float = 1000.0
    friction: float = 1.0
    meta: dict = field(default_factory=dict)

    def link(self, name: str) -> LinkSpec:
        for lk in self.links:
            if lk.name == name:
                return lk
        raise KeyError(f"no link {name!r} in {self.name}; links: {[lk.name for lk in self.links]}")

    def joint_of(self, child: str) -> JointSpec | None:
        for j in self.joints:
            if j.child == child:
                return j
        return None

    def movable_joints(self) -> list[JointSpec]:
        return [j for j in self.joints if j.type != "fixed"]

    def validate(self) -> None:
        names = [lk.name for lk in self.links]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate link names in {self.name}: {names}")
        children = set()
        for j in self.joints:
            if j.parent not in names or j.child not in names:
                raise ValueError(f"joint {j.name} joins unknown links {j.parent!r} -> {j.child!r}")
            if j.child in children:
                raise ValueError(f"link {j.child} has two parent joints")
            children.add(j.child)
            if j.type in ("revolute", "prismatic") and not j.lower <= j.upper:
                raise ValueError(f"joint {j.name}: lower {j.lower} > upper {j.upper}")
        roots = [n for n in names if n not in children]
        if roots != [names[0]]:
            raise ValueError(f"{self.name} must have exactly the first link as root, found roots {roots}")


def enclosing_half_extents(shape) -> np.ndarray:
    """Half extents, in the part's frame, of the box enclosing ``shape`` (cylinders lie along x)."""
    if isinstance(shape, Box):
        return np.asarray(shape.half_size, float)
    if isinstance(shape, Cylinder):
        return np.array([shape.half_length, shape.radius, shape.radius])
    if isinstance(shape, Sphere):
        return np.full(3, shape.radius)
    raise TypeError(f"no enclosing box for a {type(shape).__name__}")


def link_poses(spec: ArticulationSpec, q: dict[str, float] | None = None) -> dict[str, np.ndarray]:
    """World 4x4 pose of every link with joint positions ``q`` by joint name (others at 0)."""
    q = q or {}
    poses = {spec.links[0].name: np.eye(4)}
    for link in spec.links[1:]:
        joint = spec.joint_of(link.name)
        motion = np.eye(4)
        value = q.get(joint.name, 0.0)
        if joint.type == "prismatic":
            motion[:3, 3] = np.asarray(joint.axis) * value
        elif joint.type in ("revolute", "continuous"):
            motion = Pose(q=quat_about(joint.axis, value)).matrix()
        poses[link.name] = poses[joint.parent] @ joint.origin.matrix() @ motion
    return poses
