"""Handle estimates: centroid, principal axis and orientation class, from handle points merged
over several steps (the seed paper: at least 50 points or 10 steps, whichever comes first,
before the estimate is trusted, because a handle 1.7 m away covers only 10-30 pixels).

The handle frame: ``front_normal`` is the outward normal of the door/drawer front near the
handle (fitted to the target-link points), ``axis`` the handle's long direction within the
front plane, and ``across`` = ``front_normal x axis``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cloud import as_points, pca, robust_range, voxel_downsample
from .config import HandleConfig, default_config
from .planes import Plane, fit_plane

ORIENTATIONS = ("horizontal", "vertical", "knob")


@dataclass(frozen=True)
class HandleEstimate:
    """What is known about the handle. ``seen`` False: nothing usable (other fields ``None``)."""

    seen: bool
    ready: bool = False  # enough evidence merged for the centroid to be used
    n_points: int = 0  # merged (voxelised) handle points
    n_steps: int = 0  # observations merged
    centroid_m: np.ndarray | None = None  # (3,) world frame
    axis: np.ndarray | None = None  # (3,) unit, the long direction (sign: +z or +y first)
    across: np.ndarray | None = None  # (3,) unit, in the front plane, perpendicular to axis
    front_normal: np.ndarray | None = None  # (3,) unit, out of the door/drawer front
    extents_m: np.ndarray | None = None  # (3,) robust extents along axis, across, front_normal
    axis_point_m: np.ndarray | None = None  # (3,) on the bar's (or knob's) central line: the
    # front-most surface less half the thickness across (the camera sees the front only)
    orientation: str = "unknown"  # "horizontal" | "vertical" | "knob" | "unknown"
    front_plane: Plane | None = None


NOT_SEEN = HandleEstimate(seen=False)


def _canonical(axis: np.ndarray) -> np.ndarray:
    """Fix a direction's sign (upwards, else towards +y, else +x) so estimates compare."""
    for k in (2, 1, 0):
        if abs(axis[k]) > 1e-6:
            return axis if axis[k] > 0 else -axis
    return axis


def fit_front_plane(surface_points, handle_centroid: np.ndarray, cfg: HandleConfig | None = None, rng=0) -> Plane:
    """The door/drawer front near the handle, normal pointing out (towards the handle side)."""
    cfg = cfg or default_config().handle
    s = as_points(surface_points)
    if len(s) == 0:
        return Plane(False)
    near = s[np.linalg.norm(s - handle_centroid, axis=1) <= cfg.front_fit_radius_m]
    if len(near) < 10:
        near = s
    plane = fit_plane(near, inlier_m=cfg.front_inlier_m, iterations=cfg.front_iterations, rng=rng, min_inliers=10)
    if not plane.seen:
        return plane
    return plane.oriented_towards(handle_centroid - plane.point_m)


def estimate_handle(handle_points, front_plane: Plane | None = None, cfg: HandleConfig | None = None,
                    n_steps: int = 1) -> HandleEstimate:
    """Centroid, axis and orientation class of (merged, voxelised) handle points.

    Without a ``front_plane`` the frame comes from the handle's own 3D PCA (less reliable:
    a short bar's standoff can look longer than the bar).
    """
    cfg = cfg or default_config().handle
    p = as_points(handle_points)
    if len(p) < cfg.min_points:
        return HandleEstimate(seen=False, n_points=len(p), n_steps=n_steps)
    mean = p.mean(0)
    if front_plane is not None and front_plane.seen:
        n = np.asarray(front_plane.normal, float)
        inplane = (p - mean) - np.outer((p - mean) @ n, n)
        _, _, vecs = pca(inplane)
        axis = vecs[:, 0] - np.dot(vecs[:, 0], n) * n
        if np.linalg.norm(axis) < 1e-9:  # points on a line along the normal: any in-plane axis
            axis = np.cross(n, [0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.cross(n, [1.0, 0.0, 0.0])
        axis /= np.linalg.norm(axis)
    else:
        _, _, vecs = pca(p)
        axis, n = vecs[:, 0], vecs[:, 2]
    axis = _canonical(axis)
    across = np.cross(n, axis)
    frame = np.stack([axis, across, n], axis=1)  # columns
    local = (p - mean) @ frame
    lo_hi = [robust_range(local[:, k], cfg.extent_percentile) for k in range(3)]
    extents = np.array([hi - lo for lo, hi in lo_hi])
    # Along the two in-plane axes the middle of the robust extent (no density bias from the
    # side facing the camera); out of the plane the mean, because the standoff posts behind a
    # bar are thin and the bar dominates.
    centre_local = np.array([(lo_hi[0][0] + lo_hi[0][1]) / 2, (lo_hi[1][0] + lo_hi[1][1]) / 2, local[:, 2].mean()])
    centroid = mean + frame @ centre_local
    front_most = float(np.percentile(local[:, 2], 100.0 - cfg.extent_percentile))
    axis_point = mean + frame @ np.array([centre_local[0], centre_local[1], front_most - extents[1] / 2])
    long_, short = extents[0], max(extents[1], 1e-4)
    if long_ < cfg.knob_max_length_m or long_ / short < cfg.bar_min_elongation:
        orientation = "knob"
    elif abs(axis[2]) >= cfg.vertical_min_cos:
        orientation = "vertical"
    else:
        orientation = "horizontal"
    ready = len(p) >= cfg.ready_min_points or n_steps >= cfg.ready_min_steps
    return HandleEstimate(True, ready, len(p), n_steps, centroid, axis, across, n, extents, axis_point,
                          orientation, front_plane)


class HandleAccumulator:
    """Merges handle points over steps. Feed it only while the handle stays put (before the
    grasp): points of a moving handle would smear. ``reset()`` starts over."""

    def __init__(self, cfg: HandleConfig | None = None):
        self.cfg = cfg or default_config().handle
        self.reset()

    def reset(self) -> None:
        self._points = np.zeros((0, 3))
        self._surface = np.zeros((0, 3))
        self.n_steps = 0
        self.front_plane: Plane | None = None
        self.estimate: HandleEstimate = NOT_SEEN

    @property
    def points(self) -> np.ndarray:
        """Merged, voxelised handle points (M, 3)."""
        return self._points

    @property
    def surface_points(self) -> np.ndarray:
        """Latest door/drawer points (target link without the handle) given to :meth:`add`."""
        return self._surface

    def add(self, handle_points, surface_points=None) -> HandleEstimate:
        """Merge one observation's handle points (and refresh the front plane from the target
        link's non-handle points, if given); return the updated estimate."""
        self.n_steps += 1
        new = as_points(handle_points)
        if len(new):
            merged = voxel_downsample(np.concatenate([self._points, new]), self.cfg.voxel_m)
            self._points = merged[-self.cfg.max_points:]
        surface = as_points(surface_points)
        if len(surface):
            self._surface = surface
        if len(self._points) >= self.cfg.min_points and len(self._surface):
            centre = self._points.mean(0)
            plane = fit_front_plane(self._surface, centre, self.cfg)
            if plane.seen:
                self.front_plane = plane
        self.estimate = estimate_handle(self._points, self.front_plane, self.cfg, self.n_steps)
        return self.estimate

    def add_observation(self, cloud) -> HandleEstimate:
        """Convenience: :meth:`add` from a cabinet :class:`~az_manipulator.perception.cloud.SegmentedCloud`."""
        handle = cloud.mask("handle")
        return self.add(cloud.xyz[handle], cloud.xyz[cloud.mask("target_link") & ~handle])
