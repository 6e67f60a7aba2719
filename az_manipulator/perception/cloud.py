"""The challenge point cloud as named parts: masks, floor and robot removal, voxel grids.

Everything here is numpy in, numpy out. Coordinates are metres in the world frame.
A malformed observation (missing keys, wrong shapes) raises
:class:`~az_manipulator.obs_format.ObservationError`; bad points (NaN, inf, absurdly far)
are silently dropped, because a renderer may produce them and they carry no information.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..obs_format import TASK_SEG, ObservationError, check_observation
from .config import CloudConfig, default_config


@dataclass(frozen=True)
class SegmentedCloud:
    """Valid points of one observation with their masks by name (``handle``, ``target_link``,
    ``robot`` for cabinets; ``robot`` for PushChair / MoveBucket)."""

    xyz: np.ndarray  # (N, 3) float64, metres, world frame, all finite
    rgb: np.ndarray  # (N, 3) float32 in [0, 1]
    masks: dict  # name -> (N,) bool

    def __len__(self) -> int:
        return len(self.xyz)

    def mask(self, name: str) -> np.ndarray:
        if name not in self.masks:
            raise KeyError(f"no mask {name!r}; this cloud has {sorted(self.masks)}")
        return self.masks[name]

    def points(self, name: str) -> np.ndarray:
        """(M, 3) points of mask ``name`` (possibly empty)."""
        return self.xyz[self.mask(name)]

    def unmasked(self) -> np.ndarray:
        """Points in no mask: for PushChair / MoveBucket the object, target and scenery."""
        if not self.masks:
            return self.xyz
        any_mask = np.any(np.stack(list(self.masks.values()), axis=1), axis=1)
        return self.xyz[~any_mask]

    def select(self, keep: np.ndarray) -> "SegmentedCloud":
        return SegmentedCloud(self.xyz[keep], self.rgb[keep], {k: v[keep] for k, v in self.masks.items()})

    def without(self, name: str) -> "SegmentedCloud":
        return self.select(~self.mask(name))


def valid_points(xyz: np.ndarray, max_abs_coord_m: float = np.inf) -> np.ndarray:
    """(N,) bool: finite and within ``max_abs_coord_m`` of the origin on every axis."""
    xyz = np.asarray(xyz)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise ObservationError(f"points must have shape (N, 3), got {xyz.shape}")
    with np.errstate(invalid="ignore"):
        return np.all(np.isfinite(xyz), axis=1) & np.all(np.abs(xyz) <= max_abs_coord_m, axis=1)


def as_points(points) -> np.ndarray:
    """``points`` as a float64 (M, 3) array of finite rows only; ``None`` gives an empty one."""
    if points is None:
        return np.zeros((0, 3))
    p = np.asarray(points, dtype=np.float64)
    if p.size == 0:
        return np.zeros((0, 3))
    if p.ndim != 2 or p.shape[1] != 3:
        raise ObservationError(f"points must have shape (N, 3), got {p.shape}")
    return p[valid_points(p)]


def above_ground(xyz: np.ndarray, ground_z_m: float) -> np.ndarray:
    """(N,) bool: strictly above the floor height ``ground_z_m``."""
    return np.asarray(xyz)[:, 2] > ground_z_m


def split_observation(obs, task: str, cfg: CloudConfig | None = None, drop_ground: bool = True) -> SegmentedCloud:
    """Check ``obs`` and return its valid points (floor removed unless ``drop_ground`` is False)."""
    cfg = cfg or default_config().cloud
    if task not in TASK_SEG:
        raise ObservationError(f"unknown task {task!r}; choose from {sorted(TASK_SEG)}")
    try:
        check_observation(obs, task)
    except (TypeError, AttributeError) as err:  # e.g. a scalar where an array belongs
        raise ObservationError(f"malformed observation for {task}: {err}") from err
    pc = obs["pointcloud"]
    try:
        xyz = np.asarray(pc["xyz"], dtype=np.float64)
        rgb = np.asarray(pc["rgb"], dtype=np.float32)
        seg = np.asarray(pc["seg"]).astype(bool)
    except (TypeError, ValueError) as err:
        raise ObservationError(f"pointcloud arrays are not numeric: {err}") from err
    keep = valid_points(xyz, cfg.max_abs_coord_m)
    if drop_ground:
        keep &= xyz[:, 2] > cfg.ground_z_m  # NaN compares False: already dropped
    masks = {name: seg[keep, i] for i, name in enumerate(TASK_SEG[task])}
    return SegmentedCloud(xyz[keep], rgb[keep], masks)


def remove_robot(cloud: SegmentedCloud) -> SegmentedCloud:
    """The cloud without the robot's own points."""
    return cloud.without("robot")


def voxel_downsample(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """One point per occupied voxel of edge ``voxel_m``: the mean of the points in it.

    Keeps the first-seen order of voxels, so results are deterministic.
    """
    p = as_points(points)
    if len(p) == 0 or voxel_m <= 0:
        return p
    keys = np.floor(p / voxel_m).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    sums = np.zeros((len(first), 3))
    np.add.at(sums, inverse, p)
    counts = np.bincount(inverse, minlength=len(first)).astype(float)
    means = sums / counts[:, None]
    return means[np.argsort(first, kind="stable")]


def cluster_labels(points: np.ndarray, cell_m: float) -> tuple[np.ndarray, int] | None:
    """(label per point, 1..n; n): the 3D-connected (26-neighbour) groups of occupied grid
    cells of size ``cell_m``. None for an absurd extent (clustering it would allocate too much)."""
    from scipy import ndimage

    p = as_points(points)
    keys = np.floor((p - p.min(0)) / cell_m).astype(np.int64)
    shape = keys.max(0) + 1
    if np.prod(shape) > 50_000_000:
        return None
    grid = np.zeros(shape, dtype=bool)
    grid[tuple(keys.T)] = True
    labels, n = ndimage.label(grid, structure=np.ones((3, 3, 3)))
    return labels[tuple(keys.T)], int(n)


def largest_cluster(points: np.ndarray, cell_m: float) -> np.ndarray:
    """(N,) bool of the points in the largest 3D-connected group of occupied grid cells."""
    p = as_points(points)
    if len(p) == 0:
        return np.zeros(0, bool)
    clusters = cluster_labels(p, cell_m)
    if clusters is None or clusters[1] <= 1:  # absurd extent: give up on clustering; or one group
        return np.ones(len(p), bool)
    point_labels = clusters[0]
    best = np.bincount(point_labels)[1:].argmax() + 1
    return point_labels == best


def pca(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mean, eigenvalues descending, eigenvectors as columns) of ``points`` (M >= 1)."""
    p = np.asarray(points, dtype=np.float64)
    mean = p.mean(0)
    cov = np.cov((p - mean).T) if len(p) > 1 else np.zeros((p.shape[1], p.shape[1]))
    cov = np.atleast_2d(cov)
    w, v = np.linalg.eigh(cov)
    order = np.argsort(w)[::-1]
    return mean, w[order], v[:, order]


def robust_range(values: np.ndarray, percentile: float) -> tuple[float, float]:
    """(low, high) percentiles of ``values``: the extent without its outliers."""
    lo, hi = np.percentile(values, [percentile, 100.0 - percentile])
    return float(lo), float(hi)
