"""Antipodal grasps on a door or drawer handle.

A pair of handle points is antipodal when the line between them lies inside both contacts'
friction cones: each outward surface normal points away from the other contact within
``friction_cone_deg``. The camera sees only the front of a handle, so by default the unseen
back is added first by the handle's symmetry (a bar is symmetric about its central line, a
knob about the line through its centre along the front normal): a 180-degree turn about that
line maps each seen point, with its normal, onto the hidden side.

Kept pairs give grasps whose approach (gripper +z) is horizontal, into the door/drawer front,
and whose closing axis (gripper +y) is vertical ("vertical" grasps, for horizontal bars) or
horizontal within the front plane ("horizontal" grasps, for vertical bars); knobs take both. Grasps are ranked by
the distance of the grasp point to the handle centroid and by the fingertips' clearance from
the door/drawer surface (the target-link points without the handle).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.spatial import cKDTree

from .cloud import as_points
from .config import GraspConfig, default_config
from .handle import HandleEstimate

WORLD_UP = np.array([0.0, 0.0, 1.0])
# Closing axes a handle's shape allows (1 vertical, 2 horizontal): fingers close across a bar,
# never along it; a knob takes either.
ALLOWED_KINDS = {"horizontal": (1,), "vertical": (2,), "knob": (1, 2)}


@dataclass(frozen=True)
class Grasp:
    """A parallel-jaw grasp in the world frame.

    ``rotation`` columns are the gripper's x, y (closing: the line between the finger pads)
    and z (approach: from the palm towards the object) axes; ``position_m`` is the point
    midway between the two contacts.
    """

    position_m: np.ndarray  # (3,)
    rotation: np.ndarray  # (3, 3)
    width_m: float  # distance between the two contacts
    score: float  # in [0, 1], higher is better
    kind: str  # "vertical" (closing axis vertical) | "horizontal"
    clearance_m: float  # fingertips to the door/drawer surface (inf: no surface seen)

    @property
    def approach(self) -> np.ndarray:
        return self.rotation[:, 2]

    @property
    def closing(self) -> np.ndarray:
        return self.rotation[:, 1]

    def pose_matrix(self) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.position_m
        return m


@lru_cache(maxsize=1)
def _open3d():
    """open3d, imported once on first use (it takes ~1 s), or None if it cannot load."""
    try:
        import open3d
    except ImportError:
        return None
    return open3d


def estimate_normals(points: np.ndarray, radius_m: float, max_nn: int) -> np.ndarray:
    """Unit surface normals (unoriented) from each point's neighbourhood (open3d's hybrid
    radius / k-nearest search; a numpy fallback with the same definition if open3d cannot load)."""
    p = np.asarray(points, dtype=np.float64)
    if len(p) == 0:
        return np.zeros((0, 3))
    o3d = _open3d()
    if o3d is None:  # e.g. a machine without libusb-1.0, which open3d's wheel links against
        return estimate_normals_numpy(p, radius_m, max_nn)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(p))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius_m, max_nn=max_nn))
    n = np.asarray(pcd.normals)
    return n if len(n) == len(p) else estimate_normals_numpy(p, radius_m, max_nn)


def estimate_normals_numpy(points: np.ndarray, radius_m: float, max_nn: int) -> np.ndarray:
    """Normals as the least-variance direction of up to ``max_nn`` neighbours within ``radius_m``."""
    p = np.asarray(points, dtype=np.float64)
    n = np.zeros_like(p)
    n[:, 2] = 1.0
    if len(p) < 3:
        return n
    tree = cKDTree(p)
    dist, idx = tree.query(p, k=min(max_nn, len(p)))
    for i in range(len(p)):
        nb = p[idx[i][dist[i] <= radius_m]]
        if len(nb) >= 3:
            w, v = np.linalg.eigh(np.cov((nb - nb.mean(0)).T))
            n[i] = v[:, 0]
    return n


def _symmetry_line(handle: HandleEstimate) -> tuple[np.ndarray, np.ndarray]:
    """(point, direction) of the handle's symmetry line."""
    if handle.orientation == "knob":
        return handle.axis_point_m, handle.front_normal
    return handle.axis_point_m, handle.axis


def _orient_outward(points, normals, line_point, line_dir, fallback):
    rel = points - line_point
    radial = rel - np.outer(rel @ line_dir, line_dir)
    ref = np.where(np.linalg.norm(radial, axis=1, keepdims=True) > 1e-3, radial, fallback)
    sign = np.where(np.sum(normals * ref, axis=1) < 0, -1.0, 1.0)
    return normals * sign[:, None]


def _mirror(points, normals, line_point, line_dir):
    """Turn points and normals 180 degrees about the line."""
    rel = points - line_point
    along = np.outer(rel @ line_dir, line_dir)
    mirrored = line_point + 2 * along - rel
    n_along = np.outer(normals @ line_dir, line_dir)
    return mirrored, 2 * n_along - normals


def _snap_closing(d: np.ndarray, approach: np.ndarray, snap_cos: float):
    """Closing axes (M, 3) for contact directions ``d`` (M, 3), snapped to vertical or to the
    horizontal in the front plane, and kind codes (0 rejected, 1 vertical, 2 horizontal)."""
    y = d - np.outer(d @ approach, approach)
    norm = np.linalg.norm(y, axis=1)
    y = y / np.maximum(norm, 1e-12)[:, None]
    horizontal = np.cross(WORLD_UP, approach)
    horizontal /= np.linalg.norm(horizontal)
    h_dot = y @ horizontal
    kind = np.zeros(len(d), dtype=int)
    kind[(np.abs(h_dot) >= snap_cos) & (norm > 1e-9)] = 2
    kind[(np.abs(y[:, 2]) >= snap_cos) & (norm > 1e-9)] = 1
    closing = np.where((kind == 1)[:, None], WORLD_UP, horizontal * np.where(h_dot < 0, -1.0, 1.0)[:, None])
    return closing, kind


def _clearance(position, closing, approach, half_width, depth, surface_tree) -> np.ndarray:
    """(M,) smallest distance from sample points along both fingertips to the surface."""
    if surface_tree is None:
        return np.full(len(position), np.inf)
    ts = np.linspace(0.0, depth, 4)
    samples = [position + s * half_width[:, None] * closing + t * approach for s in (-1.0, 1.0) for t in ts]
    d, _ = surface_tree.query(np.concatenate(samples))
    return d.reshape(len(samples), len(position)).min(axis=0)


def sample_antipodal_grasps(handle_points, handle: HandleEstimate, surface_points=None,
                            cfg: GraspConfig | None = None) -> list[Grasp]:
    """Ranked grasps (best first, at most ``cfg.max_grasps``) on ``handle_points`` (metres,
    world frame; the accumulator's merged points). Empty when the handle is not seen or no
    antipodal pair fits the gripper."""
    cfg = cfg or default_config().grasp
    p = as_points(handle_points)
    if not handle.seen or handle.front_normal is None or len(p) < 3:
        return []
    approach = -np.asarray(handle.front_normal, float)
    approach[2] = 0.0  # doors and drawers face sideways: approach horizontally
    if np.linalg.norm(approach) < 1e-6:
        return []
    approach /= np.linalg.norm(approach)

    line_point, line_dir = _symmetry_line(handle)
    normals = estimate_normals(p, cfg.normal_radius_m, cfg.normal_max_nn)
    normals = _orient_outward(p, normals, line_point, line_dir, -approach)
    cand_p, cand_n = p, normals
    if cfg.mirror_completion:
        mp, mn = _mirror(p, normals, line_point, line_dir)
        cand_p, cand_n = np.concatenate([p, mp]), np.concatenate([normals, mn])
    tree = cKDTree(cand_p)
    rng = np.random.default_rng(cfg.seed)
    seeds = np.arange(len(p))
    if len(seeds) > cfg.max_seed_points:
        seeds = np.sort(rng.choice(seeds, cfg.max_seed_points, replace=False))
    neighbours = tree.query_ball_point(p[seeds], cfg.max_width_m)
    ii = np.repeat(seeds, [len(nb) for nb in neighbours])
    jj = np.fromiter((j for nb in neighbours for j in nb), dtype=np.int64, count=len(ii))
    if len(ii) == 0:
        return []
    d = cand_p[jj] - p[ii]
    width = np.linalg.norm(d, axis=1)
    ok = width >= cfg.min_width_m
    ii, jj, d, width = ii[ok], jj[ok], d[ok], width[ok]
    d = d / width[:, None]
    cone_cos = np.cos(np.radians(cfg.friction_cone_deg))
    ok = (np.sum(normals[ii] * -d, axis=1) >= cone_cos) & (np.sum(cand_n[jj] * d, axis=1) >= cone_cos)
    ii, jj, d, width = ii[ok], jj[ok], d[ok], width[ok]
    closing, kind = _snap_closing(d, approach, np.cos(np.radians(cfg.axis_snap_deg)))
    ok = np.isin(kind, ALLOWED_KINDS.get(handle.orientation, (1, 2)))
    ii, jj, width, closing, kind = ii[ok], jj[ok], width[ok], closing[ok], kind[ok]
    if len(ii) == 0:
        return []
    position = (p[ii] + cand_p[jj]) / 2

    surface = as_points(surface_points)
    surface_tree = cKDTree(surface) if len(surface) else None
    clearance = _clearance(position, closing, approach, width / 2, cfg.finger_depth_m, surface_tree)
    d_centroid = np.linalg.norm(position - handle.centroid_m, axis=1)
    score = (cfg.centroid_weight * np.exp(-d_centroid / cfg.centroid_scale_m)
             + cfg.clearance_weight * np.minimum(1.0, clearance / cfg.clearance_ref_m))
    score /= cfg.centroid_weight + cfg.clearance_weight
    ok = clearance >= cfg.min_clearance_m
    if not ok.any():
        return []
    # One grasp per (kind, dedup cell): the best-scoring one.
    keys = np.column_stack([kind, np.floor(position / cfg.dedup_m).astype(np.int64)])
    order = np.flatnonzero(ok)[np.argsort(-score[ok], kind="stable")]
    _, first = np.unique(keys[order], axis=0, return_index=True)
    chosen = order[np.sort(first)][:cfg.max_grasps]
    grasps = []
    for k in chosen:
        x = np.cross(closing[k], approach)
        rot = np.stack([x, closing[k], approach], axis=1)
        grasps.append(Grasp(position[k], rot, float(width[k]), float(score[k]),
                            "vertical" if kind[k] == 1 else "horizontal", float(clearance[k])))
    return grasps
