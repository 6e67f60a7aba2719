"""Perception (policy side): challenge point cloud -> task features.

The dual-arm tasks' own estimators live in their task packages (the chair's backrest frame and
seat in :mod:`az_manipulator.policies.chair.perception`, the bucket's rim in
:mod:`az_manipulator.policies.bucket.perception`); the cut of the cloud to their object is
:mod:`.objects`.

Never imports the simulator: everything here works on the plain-numpy observation
(``obs["agent"]``, ``obs["pointcloud"]``), so it runs on recorded fixtures and on a real robot
alike. Pure functions return small frozen dataclasses. Parameters: ``configs/perception.yaml``
(:class:`PerceptionConfig`). The cabinet handle, its grasps and the door / drawer opening are
the cabinet package's (:mod:`az_manipulator.policies.cabinet.perception`, ``.opening``).

"Not seen" is a result, not an error: every estimate has ``seen`` (False when masks are empty,
points too few or invalid). A malformed observation raises
:class:`~az_manipulator.obs_format.ObservationError`.
"""
from ..obs_format import ObservationError
from .cloud import SegmentedCloud, above_ground, remove_robot, split_observation, valid_points, voxel_downsample
from .config import PerceptionConfig, default_config
from .planes import Plane, fit_plane

__all__ = [
    "ObservationError", "PerceptionConfig", "default_config",
    "SegmentedCloud", "split_observation", "valid_points", "above_ground", "remove_robot", "voxel_downsample",
    "Plane", "fit_plane",
]
