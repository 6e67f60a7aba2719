"""What a cabinet policy knows about its episode, updated once per step from the observation:
the merged handle, its grasp candidates, the closed front's reference, and how far the
drawer / door has opened since (with a history for stall detection).

Sim-free: built only from the challenge observation and forward kinematics.
"""
from __future__ import annotations

from collections import deque

import numpy as np

from az_manipulator.policies import cabinet_features as F
from az_manipulator.policies.cabinet_config import CabinetPolicyConfig

HISTORY_STEPS = 64  # enough for any stall window
REESTIMATE_GROWTH = 1.05  # re-estimate the handle once its merged points grew by 5 %


class CabinetScene:
    def __init__(self, cfg: CabinetPolicyConfig, kind: str):
        self.cfg, self.kind = cfg, kind  # kind: "drawer" | "door"
        h = cfg.handle
        self.handle_points = F.PointAccumulator(h.voxel_m, h.max_points)
        self.face_points = F.PointAccumulator(h.voxel_m, 4 * h.max_points)
        self.handle: F.HandleEstimate | None = None
        self.grasps: list[F.GraspCandidate] = []
        self.touched = False  # fingers have closed on (or near) the handle since it was last merged
        self.closed_ref: float | None = None  # drawer: front x when closed
        self.hinge: F.Hinge | None = None
        self.closed_direction: float | None = None
        self.handle_angle = 0.0  # door angle at which the handle points were merged
        self.progress: float | None = None  # drawer opening (m) or door angle (rad), from the cloud
        self.at_limit = False  # the target stopped while being led: it is at its joint limit
        self.handle_z: float | None = None  # handle height when closed (a door turns about z: it stays)
        self.history: deque[float] = deque(maxlen=HISTORY_STEPS)
        self.handle_now = np.zeros((0, 3))  # this step's handle points (for logs)
        self._estimated_from = 1  # merged handle points the current estimate was made from

    # ------------------------------------------------------------------ per step
    def update(self, handle_pts: np.ndarray, link_pts: np.ndarray) -> None:
        self.handle_now = handle_pts
        if not self.touched:
            # The handle is still where it was merged: it is static until a finger touches it.
            self.handle_points.add(handle_pts)
            if self.closed_ref is None and self.hinge is None:
                self.face_points.add(link_pts)
        self._update_reference()
        self._update_progress(link_pts)
        if not self.touched and self._handle_grew():
            self._update_handle()

    def _update_reference(self) -> None:
        """Freeze the closed front's reference once the handle is known (nothing has moved yet)."""
        if self.handle is None or not self.handle.ready:
            return
        if self.kind == "drawer" and self.closed_ref is None:
            self.closed_ref = F.front_x(self.face_points.points)
        if self.kind == "door" and self.hinge is None:
            d = self.cfg.door
            pts = self.face_points.points
            self.hinge = F.estimate_hinge(pts, self.handle.centroid, self.handle.face_x_m, d.panel_thickness_m)
            if self.hinge is not None:
                self.handle_z = float(self.handle.centroid[2])
                self.closed_direction = F.panel_direction(pts, self.hinge, self._min_radius())

    def _min_radius(self) -> float:
        return 0.25 * self.hinge.width_m if self.hinge is not None else 0.0

    def _update_progress(self, link_pts: np.ndarray) -> None:
        value = None
        if self.kind == "drawer" and self.closed_ref is not None:
            x = F.front_x(link_pts)
            value = None if x is None else self.closed_ref - x
        elif self.kind == "door" and self.hinge is not None and self.closed_direction is not None:
            value = F.door_angle(link_pts, self.hinge, self.closed_direction, self._min_radius())
        if value is not None:
            self.progress = value
        if self.progress is not None:
            self.history.append(self.progress)

    def _handle_grew(self) -> bool:
        """Re-estimate only when the merged handle changed enough to matter (or is not ready yet):
        the estimate and its grasps cost a few milliseconds a step otherwise."""
        n = len(self.handle_points)
        if self.handle is not None and self.handle.ready and n < REESTIMATE_GROWTH * self._estimated_from:
            return False
        self._estimated_from = max(n, 1)
        return True

    def _update_handle(self) -> None:
        pts = self.handle_points.points
        if self.kind == "door" and self.hinge is not None and self.handle_angle != 0.0:
            # Work in the closed door's frame: the candidates assume a front in a y-z plane.
            pts = F.rotate_about_hinge(pts, self.hinge, -self.handle_angle)
        face = self.face_points.points if self.handle_angle == 0.0 else np.zeros((0, 3))
        self.handle = F.estimate_handle(pts, face, self.handle_points.steps_seen, self.cfg.handle)
        if self.handle is None:
            self.grasps = []
            return
        grasps = F.grasp_candidates(self.handle, pts, self.cfg.grasp, self.cfg.handle.round_ratio)
        if self.kind == "door" and self.hinge is not None and self.handle_angle != 0.0:
            grasps = [self._rotate_grasp(g, self.handle_angle) for g in grasps]
        self.grasps = grasps

    def _rotate_grasp(self, g: F.GraspCandidate, angle: float) -> F.GraspCandidate:
        Rz = F.rot_z(self.hinge.open_sign * angle)
        return F.GraspCandidate(F.rotate_about_hinge(g.position, self.hinge, angle), Rz @ g.closing_axis,
                                Rz @ g.approach_axis, g.score, g.label)

    # ------------------------------------------------------------------ tree hooks
    def mark_touched(self) -> None:
        self.touched = True

    def forget_handle(self) -> None:
        """After letting go: the handle may have moved, so merge it afresh."""
        self.handle_points.reset()
        self.handle, self.grasps, self.touched = None, [], False
        self.handle_angle = self.progress if (self.kind == "door" and self.progress is not None) else 0.0

    def stalled(self, steps: int, eps: float) -> bool:
        """Progress grew by less than ``eps`` over the last ``steps`` steps."""
        if len(self.history) <= steps:
            return False
        return self.history[-1] - self.history[-1 - steps] < eps

    def grasp(self, index: int) -> F.GraspCandidate | None:
        return self.grasps[index % len(self.grasps)] if self.grasps else None
