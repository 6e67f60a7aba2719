"""Points on an articulation's collision surfaces, from the simulator (privileged): what a
perfect, occlusion-free camera would see of an object, for the oracles."""
from __future__ import annotations

import numpy as np
import sapien.physx as physx
from ..single import only


def _box(half: np.ndarray, n: int, rng) -> np.ndarray:
    """Uniform on the box surface: pick faces by area, then a point on the face."""
    h = np.asarray(half, float)
    areas = np.array([h[1] * h[2], h[0] * h[2], h[0] * h[1]] * 2)
    faces = rng.choice(6, size=n, p=areas / areas.sum())
    pts = rng.uniform(-1.0, 1.0, (n, 3)) * h
    axis = faces % 3
    pts[np.arange(n), axis] = np.where(faces < 3, 1.0, -1.0) * h[axis]
    return pts


def _cylinder(radius: float, half_length: float, n: int, rng) -> np.ndarray:
    """On the side and the caps of a cylinder along local x (SAPIEN's convention)."""
    t = rng.uniform(0.0, 2 * np.pi, n)
    side = rng.uniform(0.0, 1.0, n) < (half_length / (half_length + radius / 2))
    r = np.where(side, radius, radius * np.sqrt(rng.uniform(0.0, 1.0, n)))
    x = np.where(side, rng.uniform(-half_length, half_length, n), np.sign(rng.uniform(-1, 1, n)) * half_length)
    return np.stack([x, r * np.cos(t), r * np.sin(t)], axis=1)


def _sphere(radius: float, n: int, rng) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return radius * v / np.linalg.norm(v, axis=1, keepdims=True)


def shape_points(shape, n: int, rng) -> np.ndarray:
    """``n`` points on one collision shape, in the shape's own frame."""
    if isinstance(shape, physx.PhysxCollisionShapeBox):
        return _box(np.asarray(shape.half_size), n, rng)
    if isinstance(shape, physx.PhysxCollisionShapeCylinder):
        return _cylinder(shape.radius, shape.half_length, n, rng)
    if isinstance(shape, physx.PhysxCollisionShapeCapsule):
        return _cylinder(shape.radius, shape.half_length + shape.radius, n, rng)
    if isinstance(shape, physx.PhysxCollisionShapeSphere):
        return _sphere(shape.radius, n, rng)
    if isinstance(shape, (physx.PhysxCollisionShapeConvexMesh, physx.PhysxCollisionShapeTriangleMesh)):
        v = np.asarray(shape.vertices, float) * np.asarray(shape.scale, float)
        tri = np.asarray(shape.get_triangles(), int)
        pick = tri[rng.integers(len(tri), size=n)]
        w = rng.dirichlet(np.ones(3), size=n)
        return np.einsum("nk,nkd->nd", w, v[pick])
    raise TypeError(f"unsupported collision shape {type(shape).__name__}")


class SurfaceSampler:
    """Fixed sample points on every link of ``articulation`` (a ManiSkill articulation), in
    link frames; :meth:`world` moves them with the links' current poses."""

    def __init__(self, articulation, points_per_m2: float = 4000.0, min_per_shape: int = 30, seed: int = 0):
        rng = np.random.default_rng(seed)
        self.links, self.local = [], []
        for link in articulation.get_links():
            comp = only(link)
            parts = []
            for shape in comp.get_collision_shapes():
                if isinstance(shape, physx.PhysxCollisionShapePlane):
                    continue
                n = max(min_per_shape, int(points_per_m2 * _area(shape)))
                local = shape.get_local_pose().to_transformation_matrix()
                p = shape_points(shape, n, rng)
                parts.append(p @ local[:3, :3].T + local[:3, 3])
            if parts:
                self.links.append(comp)
                self.local.append(np.concatenate(parts))

    def world(self) -> np.ndarray:
        out = []
        for comp, pts in zip(self.links, self.local):
            m = comp.entity_pose.to_transformation_matrix()
            out.append(pts @ m[:3, :3].T + m[:3, 3])
        return np.concatenate(out) if out else np.zeros((0, 3))


def _area(shape) -> float:
    if isinstance(shape, physx.PhysxCollisionShapeBox):
        x, y, z = 2 * np.asarray(shape.half_size, float)
        return 2 * (x * y + y * z + x * z)
    if isinstance(shape, (physx.PhysxCollisionShapeCylinder, physx.PhysxCollisionShapeCapsule)):
        return 2 * np.pi * shape.radius * (2 * shape.half_length + shape.radius)
    if isinstance(shape, physx.PhysxCollisionShapeSphere):
        return 4 * np.pi * shape.radius ** 2
    v = np.asarray(shape.vertices, float) * np.asarray(shape.scale, float)
    ext = v.max(axis=0) - v.min(axis=0)
    return 2 * (ext[0] * ext[1] + ext[1] * ext[2] + ext[0] * ext[2])


class PerfectViewOracle:
    """Mixin that turns a task policy into a privileged oracle over ``OBJECT_ATTR`` (the env's
    articulation it watches): the evaluator hands it the env with ``bind_env``, it runs on
    state-only observations, and :meth:`object_surface` gives the object's sampled surface.
    Put it before the policy class in the bases."""

    requires_privileged_env = True
    obs_mode = "agent"
    is_placeholder = False
    OBJECT_ATTR = ""

    def __init__(self, env_name: str, config=None):
        self.env = None
        self.sampler: SurfaceSampler | None = None
        super().__init__(env_name, config)

    def bind_env(self, env) -> None:
        self.env = getattr(env, "unwrapped", env)
        self.sampler = SurfaceSampler(getattr(self.env, self.OBJECT_ATTR))  # a new model may load each episode

    def object_surface(self) -> np.ndarray:
        if self.env is None or self.sampler is None:
            raise RuntimeError(f"{type(self).__name__} needs bind_env(env.unwrapped) before act()")
        return self.sampler.world()

