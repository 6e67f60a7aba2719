"""The fast cut of the raw challenge cloud to the one object of a dual-arm task (PushChair's
chair, MoveBucket's bucket): 192000 points a step at the full camera size, so boolean masks and
one connected-component step, nothing slower."""
from __future__ import annotations

import numpy as np

from az_manipulator.obs_format import qpos_from_agent
from az_manipulator.perception.cloud import largest_cluster
from az_manipulator.robot_geometry import BASE_XY


def object_points(obs: dict, base_xy: np.ndarray, p) -> np.ndarray:
    """Non-robot points of plausible height near the base, float64 (M, 3), world frame.

    ``p`` has ``min_z_m``, ``max_z_m`` and ``max_range_m``. The height test runs first, on all
    points, and drops the floor (and the platform top: most of the cloud); the other tests run
    on what is left. NaN and inf fail one of the comparisons and are dropped."""
    pc = obs["pointcloud"]
    p_W = np.asarray(pc["xyz"])
    if p_W.ndim != 2 or len(p_W) == 0:
        return np.zeros((0, 3))
    z = p_W[:, 2]
    with np.errstate(invalid="ignore"):
        idx = np.flatnonzero((z > p.min_z_m) & (z < p.max_z_m))
        sub = p_W[idx].astype(np.float64)
        near = np.abs(sub[:, BASE_XY] - np.asarray(base_xy)[BASE_XY]) < p.max_range_m
        keep = near[:, 0] & near[:, 1]
    keep &= ~np.asarray(pc["seg"])[idx, 0].astype(bool)
    return sub[keep]


def largest_object(points: np.ndarray, p) -> np.ndarray:
    """The largest grid-connected cluster (``p.cluster_cell_m`` cells) once there are at least
    ``p.min_points`` points; fewer are returned as they are (too few to split)."""
    if len(points) < p.min_points:
        return points
    return points[largest_cluster(points, p.cluster_cell_m)]


def object_cloud(obs: dict, base_xy: np.ndarray, p) -> np.ndarray:
    """The task's object this step: :func:`object_points` then :func:`largest_object`."""
    return largest_object(object_points(obs, base_xy, p), p)


def observed_object_cloud(obs: dict, p) -> np.ndarray:
    """:func:`object_cloud` with the base position read from the observation's dual-arm agent
    vector (for figures, tests and statistics, which hold an observation, not the policy's ``q``)."""
    base_xy = qpos_from_agent(np.asarray(obs["agent"], float), "dual")[BASE_XY]
    return object_cloud(obs, base_xy, p)
