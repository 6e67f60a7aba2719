"""Plane fits for door and drawer fronts: RANSAC with optional normal constraints, then a
least-squares refit on the inliers."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cloud import as_points, pca


@dataclass(frozen=True)
class Plane:
    """``normal . (x - point_m) = 0``; ``normal`` is a unit vector (its sign is the caller's)."""

    seen: bool
    point_m: np.ndarray | None = None  # (3,) centroid of the inliers
    normal: np.ndarray | None = None  # (3,)
    n_inliers: int = 0
    rms_m: float = float("nan")

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        return (np.asarray(points) - self.point_m) @ self.normal

    def oriented_towards(self, direction: np.ndarray) -> "Plane":
        """The same plane with its normal flipped, if needed, to have a non-negative dot product with ``direction``."""
        if not self.seen or float(np.dot(self.normal, direction)) >= 0:
            return self
        return Plane(True, self.point_m, -self.normal, self.n_inliers, self.rms_m)


NOT_SEEN = Plane(False)


def _refit(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean, _, vecs = pca(points)
    return mean, vecs[:, 2]


def _normal_ok(n: np.ndarray, near: np.ndarray | None, max_angle_deg: float | None,
               max_tilt_deg: float | None) -> bool:
    if near is not None and max_angle_deg is not None:
        if abs(float(np.dot(n, near))) < np.cos(np.radians(max_angle_deg)):
            return False
    if max_tilt_deg is not None and abs(float(n[2])) > np.sin(np.radians(max_tilt_deg)):
        return False
    return True


def fit_plane(points, inlier_m: float, iterations: int, rng: np.random.Generator | int = 0,
              near_normal: np.ndarray | None = None, max_angle_deg: float | None = None,
              max_tilt_deg: float | None = None, min_inliers: int = 3) -> Plane:
    """RANSAC plane through ``points`` (metres).

    ``near_normal`` / ``max_angle_deg``: only planes whose normal is within that angle of
    ``near_normal`` (either sign); ``max_tilt_deg``: only near-vertical planes, whose normal is
    within that angle of horizontal. Returns :data:`NOT_SEEN` when no plane has ``min_inliers``.
    """
    p = as_points(points)
    if len(p) < max(3, min_inliers):
        return NOT_SEEN
    rng = np.random.default_rng(rng)
    near = None if near_normal is None else np.asarray(near_normal, float) / np.linalg.norm(near_normal)
    best_count, best = 0, None
    idx = rng.integers(len(p), size=(iterations, 3))
    a, b, c = p[idx[:, 0]], p[idx[:, 1]], p[idx[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    for k in np.flatnonzero(norms > 1e-9):
        n = normals[k] / norms[k]
        if not _normal_ok(n, near, max_angle_deg, max_tilt_deg):
            continue
        count = int(np.count_nonzero(np.abs((p - a[k]) @ n) <= inlier_m))
        if count > best_count:
            best_count, best = count, (a[k], n)
    if best is None or best_count < min_inliers:
        return NOT_SEEN
    inl = np.abs((p - best[0]) @ best[1]) <= inlier_m
    point, normal = _refit(p[inl])
    if not _normal_ok(normal, near, max_angle_deg, max_tilt_deg):
        point, normal = p[inl].mean(0), best[1]
    if float(np.dot(normal, best[1])) < 0:
        normal = -normal
    # A second pass with the refitted plane collects inliers the sampled one just missed.
    inl = np.abs((p - point) @ normal) <= inlier_m
    if inl.sum() >= 3:
        point, refit = _refit(p[inl])
        if _normal_ok(refit, near, max_angle_deg, max_tilt_deg):
            normal = refit if float(np.dot(refit, normal)) >= 0 else -refit
    rms = float(np.sqrt(np.mean(((p[inl] - point) @ normal) ** 2))) if inl.any() else float("nan")
    return Plane(True, point, normal, int(inl.sum()), rms)
