"""Does the hand fit at a grasp? The gripper's boxes (:data:`~az_manipulator.robot_geometry.HAND_BOX_TCP`,
the open fingers) placed at a candidate's pose, tested against the points seen round the handle
that belong to neither the target link nor the robot: a table top over a low drawer, the
drawer or door beside it, the floor. A knob under an overhang can be pinched from the sides but
not from above and below (the hand is 21 cm across its fingers, 6 cm thick): candidates whose
hand would sit in seen geometry rank after the ones where it fits.

Pure numpy, world frame. The candidates themselves come from :mod:`.perception`.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from az_manipulator.policies.cabinet.config import ClearanceParams
from az_manipulator.robot_geometry import FINGER_BOX_TCP, HAND_BOX_TCP


def obstacle_points(pointcloud: dict, handle_col: int, link_col: int, robot_col: int, centre: np.ndarray,
                    radius_m: float) -> np.ndarray:
    """Points within ``radius_m`` (per axis) of ``centre`` that are not the target link, its
    handle or the robot, finite, float64 (M, 3)."""
    xyz = np.asarray(pointcloud["xyz"])
    if xyz.ndim != 2 or len(xyz) == 0:
        return np.zeros((0, 3))
    c = np.asarray(centre, xyz.dtype)
    # One axis over the whole cloud (192k points a step until the grasp), the other two on what
    # is left: a small share of the cloud lies within the radius in x.
    with np.errstate(invalid="ignore"):
        rows = np.flatnonzero(np.abs(xyz[:, 0] - c[0]) < radius_m)
        rows = rows[np.all(np.abs(xyz[rows, 1:] - c[1:]) < radius_m, axis=1)]
    seg = np.asarray(pointcloud["seg"])[rows].astype(bool)
    keep = ~(seg[:, handle_col] | seg[:, link_col] | seg[:, robot_col])
    return xyz[rows[keep]].astype(np.float64)


def _boxes(opening_m: float, margin_m: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """The hand and both open fingers as (lo, hi) boxes in the TCP frame, grown by ``margin_m``."""
    hand = (np.array(HAND_BOX_TCP[0]), np.array(HAND_BOX_TCP[1]))
    f_lo, f_hi = np.array(FINGER_BOX_TCP[0]), np.array(FINGER_BOX_TCP[1])
    shift = np.array([0.0, opening_m / 2, 0.0])
    plus = (f_lo + shift, f_hi + shift)
    minus = (np.array([f_lo[0], -f_hi[1] - shift[1], f_lo[2]]), np.array([f_hi[0], -f_lo[1] - shift[1], f_hi[2]]))
    return [(lo - margin_m, hi + margin_m) for lo, hi in (hand, plus, minus)]


def points_in_hand(points: np.ndarray, position: np.ndarray, R_WG: np.ndarray, opening_m: float,
                   margin_m: float) -> int:
    """How many of ``points`` lie inside the hand or the open fingers at TCP pose (``position``,
    ``R_WG``, columns = TCP axes in the world)."""
    if len(points) == 0:
        return 0
    local = (points - position) @ R_WG  # world -> TCP frame
    inside = np.zeros(len(points), bool)
    for lo, hi in _boxes(opening_m, margin_m):
        inside |= np.all((local >= lo) & (local <= hi), axis=1)
    return int(inside.sum())


def rank_by_clearance(grasps: list, obstacles: np.ndarray, cfg: ClearanceParams, opening_m,
                      rotation) -> list:
    """``grasps`` with those whose hand would sit in more than ``cfg.max_points`` obstacle points
    penalised by ``cfg.penalty_m`` (ranked after every clear one, kept as a last resort) and
    labelled ``blocked(n)``; stable otherwise. ``opening_m``: the finger gap, or a function of the
    candidate giving it (fingers pre-shaped to the part). ``rotation(approach, closing)`` gives a
    candidate's TCP orientation (the hand's boxes are symmetric under its two rolls)."""
    gap = opening_m if callable(opening_m) else (lambda g: opening_m)
    out = []
    for g in grasps:
        n = points_in_hand(obstacles, g.position, rotation(g.approach_axis, g.closing_axis), gap(g), cfg.margin_m)
        out.append(g if n <= cfg.max_points else replace(g, score=g.score + cfg.penalty_m, label=f"blocked({n}) {g.label}"))
    out.sort(key=lambda g: g.score)
    return out
