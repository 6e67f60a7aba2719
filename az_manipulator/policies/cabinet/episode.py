"""What a cabinet policy knows about its episode, in one object on the blackboard
(:data:`EPISODE_KEY`): updated once per step from the observation (the merged handle, its grasp
candidates, the closed front's reference, how far the drawer / door has opened since, with a
history for stall detection), and what the behaviours hand on to each other within an attempt
(the grasp pose they went for, the planned base, the plan of a push round the door's edge).

Sim-free: built only from the challenge observation and forward kinematics.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from az_manipulator.perception.cloud import largest_cluster
from az_manipulator.policies.cabinet import opening as O
from az_manipulator.policies.cabinet import perception as P
from az_manipulator.policies.cabinet.clearance import rank_by_clearance
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.robot_geometry import OPEN_FINGER_WIDTH_M

EPISODE_KEY = "episode"

HISTORY_STEPS = 64  # enough for any stall window
REESTIMATE_GROWTH = 1.05  # re-estimate the handle once its merged points grew by 5 %


FALLBACK_LABEL = "fallback("  # the antipodal sampler's axis-aligned stand-ins (too few points)


@dataclass
class GraspChoice:
    """The candidate an attempt goes for, with the wrist roll fixed when it was first chosen
    (so the wrist never flips between two equal choices)."""
    key: tuple  # (candidate label, grasp index)
    R_WG: np.ndarray  # gripper (TCP) orientation in the world
    candidate: P.GraspCandidate | None = None  # the candidate chosen (for grasp.antipodal.sticky_m)


@dataclass
class PushPlan:
    """A push round a door's free edge: where to go, frozen when the move round the edge starts,
    and the carrot of the Cartesian steps (shared by going round and reaching behind)."""
    geometry: O.PushGeometry  # where behind the door's free edge the hand goes
    theta0_rad: float  # the door's angle when the move started
    R_WG: np.ndarray  # the hand's orientation for the move
    waypoints: list  # closed-door-frame points round the edge
    waypoint: int = 0  # the one being aimed at
    carrot: dict = field(default_factory=dict)  # step_toward's state (empty: start at the TCP)


class CabinetEpisode:
    """One episode's state. The perception part changes only in :meth:`update` (once a step);
    the behaviours change the rest where their docstrings say."""

    def __init__(self, cfg: CabinetPolicyConfig, kind: Literal["drawer", "door"]):
        self.cfg, self.kind = cfg, kind
        h = cfg.handle
        self.handle_points = P.PointAccumulator(h.voxel_m, h.max_points)
        self.face_points = P.PointAccumulator(h.voxel_m, 4 * h.max_points)
        c = cfg.grasp.clearance
        self.obstacles = P.PointAccumulator(c.voxel_m, c.max_kept)  # seen geometry round the handle
        self.handle: P.HandleEstimate | None = None
        self.grasps: list[P.GraspCandidate] = []
        self.touched = False  # fingers have closed on (or near) the handle since it was last merged
        self.closed_ref: float | None = None  # drawer: front x when closed
        self.hinge: O.Hinge | None = None
        self.closed_direction: float | None = None
        self.handle_angle = 0.0  # door angle at which the handle points were merged
        self.progress: float | None = None  # drawer opening (m) or door angle (rad), from the cloud
        self.at_limit = False  # the target stopped while being led: it is at its joint limit
        self.handle_p: np.ndarray | None = None  # handle centre when closed (where a push goes along the hinge)
        self.history: deque[float] = deque(maxlen=HISTORY_STEPS)
        self._skipped_last = False  # the last door angle read was skipped as a misreading
        self.read_now = False  # this step's cloud gave the progress (else it is the last one kept)
        self.handle_now = np.zeros((0, 3))  # this step's handle points (for logs)
        self._estimated_from = 1  # merged handle points the current estimate was made from
        self._unranked: list[P.GraspCandidate] = []  # this estimate's candidates before the hand-fits test
        self._ranked_with = 1  # obstacle points the current ranking was made with
        # ---- handed on between behaviours (kept over attempts, as the trees expect)
        self.choice: GraspChoice | None = None  # PreGrasp / Grasp: the candidate and its roll
        self.X_WG_grasp: tuple[np.ndarray, np.ndarray] | None = None  # Grasp: (p_W, R_WG) it went for
        self.base_plan: np.ndarray | None = None  # PreGrasp: joint target whose base the Grasp keeps
        self.push: PushPlan | None = None  # GoRoundEdge -> ReachBehindDoor -> PushDoor (or the edge grip)
        self.edge_grips = 0  # edge grips begun this episode (GoToEdge)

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
        elif (self._clearance_open() and self._unranked
              and len(self.obstacles) >= REESTIMATE_GROWTH * self._ranked_with):
            self.grasps = self._ranked(self._unranked)  # more of the surroundings seen: rank again

    def _clearance_open(self) -> bool:
        """The hand-fits test is on and its candidates may still change: the front is closed
        and untouched (a moved door's candidates are rotated ones, a touched handle is settled)."""
        return self.cfg.grasp.clearance.check and not self.touched and self.handle_angle == 0.0

    def obstacle_centre(self) -> np.ndarray | None:
        """Where to gather obstacle points this step (the handle's centre), or None when no
        ranking will read them (:meth:`_clearance_open`) or no handle is known yet."""
        return self.handle.centroid if self._clearance_open() and self.handle is not None else None

    def add_obstacles(self, pts: np.ndarray) -> None:
        self.obstacles.add(pts)

    def _update_reference(self) -> None:
        """Freeze the closed front's reference once the handle is known (nothing has moved yet)."""
        if self.handle is None or not self.handle.ready:
            return
        if self.kind == "drawer" and self.closed_ref is None:
            self.closed_ref = O.front_x(self.face_points.points)
        if self.kind == "door" and self.hinge is None:
            d = self.cfg.door
            pts = self.face_points.points
            rule = O.HingeRule(d.hinges == "any", d.hinge_centred_max, d.hinge_edge_min)
            self.hinge = O.estimate_hinge(pts, self.handle.centroid, self.handle.face_x_m, d.panel_thickness_m, rule)
            if self.hinge is not None:
                self.handle_p = np.asarray(self.handle.centroid, float).copy()
                self.closed_direction = O.panel_direction(pts, self.hinge, self._min_radius())
                if self.cfg.door.lever_weight > 0 and not self.touched:
                    self._update_handle()  # the candidates ranked with the hinge known

    def _min_radius(self) -> float:
        return 0.25 * self.hinge.width_m if self.hinge is not None else 0.0

    def _update_progress(self, link_pts: np.ndarray) -> None:
        value = None
        if self.kind == "drawer" and self.closed_ref is not None:
            x = O.front_x(link_pts)
            value = None if x is None else self.closed_ref - x
        elif self.kind == "door" and self.hinge is not None and self.closed_direction is not None:
            value = O.door_angle(link_pts, self.hinge, self.closed_direction, self._min_radius())
            if value is not None and self.progress is not None and not self._skipped_last and \
                    abs(value - self.progress) > self.cfg.door.max_step_rad:
                value = None  # a misreading: keep the last angle (one step: a door falling open is fast)
                self._skipped_last = True
            else:
                self._skipped_last = False
        self.read_now = value is not None
        if value is not None:
            self.progress = value
        if self.progress is not None:
            self.history.append(self.progress)

    def follow_hand(self, angle: float) -> None:
        """The door was not read this step (out of view, or a misreading skipped): its angle is
        ``angle``, taken from the hand that holds it, rather than the last one read (a stall)."""
        if self.read_now or not self.history:
            return
        self.progress = angle
        self.history[-1] = angle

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
        cell = self.cfg.handle.cluster_cell_m
        if cell is not None and len(pts):
            pts = pts[largest_cluster(pts, cell)]  # one of several knobs, not the gap between them
        if self.kind == "door" and self.hinge is not None and self.handle_angle != 0.0:
            # Work in the closed door's frame: the candidates assume a front in a y-z plane.
            pts = O.rotate_about_hinge(pts, self.hinge, -self.handle_angle)
        face = self.face_points.points if self.handle_angle == 0.0 else np.zeros((0, 3))
        self.handle = P.estimate_handle(pts, face, self.handle_points.steps_seen, self.cfg.handle)
        if self.handle is None:
            self.grasps, self._unranked = [], []
            return
        grasps = self._by_lever(P.grasp_candidates(self.handle, pts, self.cfg.grasp, self.cfg.handle.round_ratio))
        self._unranked = grasps
        grasps = self._ranked(grasps)
        if self.kind == "door" and self.hinge is not None and self.handle_angle != 0.0:
            grasps = [self._rotate_grasp(g, self.handle_angle) for g in grasps]
        self.grasps = grasps

    def _by_lever(self, grasps: list) -> list:
        """Door candidates (in the closed door's frame) with ``door.lever_weight`` x their radius
        beyond the handle centre's taken off the score: a pinch holds a fixed pull, and the pull a
        turn costs falls as 1 / radius. Only a handle running across the hinge's direction (a
        horizontal bar on a side door) has candidates at different radii."""
        w = self.cfg.door.lever_weight if self.kind == "door" else 0.0
        if w <= 0 or self.hinge is None or not grasps:
            return grasps
        r0 = O.radius_from_hinge(self.handle.centroid, self.hinge)
        out = [replace(g, score=g.score - w * (O.radius_from_hinge(g.position, self.hinge) - r0)) for g in grasps]
        out.sort(key=lambda g: g.score)
        return out

    def _ranked(self, grasps: list) -> list:
        """``grasps`` ranked by whether the hand fits (closed fronts, with the test on)."""
        if not self._clearance_open():
            return grasps
        self._ranked_with = max(len(self.obstacles), 1)
        return rank_by_clearance(grasps, self.obstacles.points, self.cfg.grasp.clearance,
                                 lambda g: self.finger_gap_m(g.closing_axis),
                                 lambda approach, closing: P.grasp_rotation(approach, closing, None))

    def finger_gap_m(self, closing_axis) -> float:
        """How far apart the fingers reach a grasp closing along ``closing_axis``: the handle's seen
        extent across that line plus ``grasp.preshape_margin_m`` a side, never more than fully open
        (fully open without the margin or a handle). A closing line along neither front axis (a
        door turned 90 deg about its hinge) takes the wider extent."""
        margin = self.cfg.grasp.preshape_margin_m
        if margin is None or self.handle is None:
            return OPEN_FINGER_WIDTH_M
        h = self.handle
        along_front = np.max(np.abs(np.asarray(closing_axis, float))[1:]) >= 0.5
        part = h.extent_across(closing_axis) if along_front else max(h.extent_y_m, h.extent_z_m)
        return float(min(OPEN_FINGER_WIDTH_M, part + 2.0 * margin))

    def _rotate_grasp(self, g: P.GraspCandidate, angle: float) -> P.GraspCandidate:
        R = O.hinge_rotation(self.hinge, angle)
        # replace: the rest (the score, the label, whether the pads fit behind the part) stays.
        return replace(g, position=O.rotate_about_hinge(g.position, self.hinge, angle),
                       closing_axis=R @ g.closing_axis, approach_axis=R @ g.approach_axis)

    # ------------------------------------------------------------------ questions (no side effects)
    def references_ready(self) -> bool:
        """The handle is merged, has grasps, and the closed front's reference is frozen."""
        if self.handle is None or not self.handle.ready or not self.grasps:
            return False
        return self.closed_ref is not None if self.kind == "drawer" else self.hinge is not None

    def stalled(self, steps: int, eps: float) -> bool:
        """Progress grew by less than ``eps`` over the last ``steps`` steps."""
        if len(self.history) <= steps:
            return False
        return self.history[-1] - self.history[-1 - steps] < eps

    def grasp(self, index: int) -> P.GraspCandidate | None:
        return self.grasps[index % len(self.grasps)] if self.grasps else None

    # ------------------------------------------------------------------ what behaviours change
    def choose_grasp(self, index: int, R_WG_now: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(p_W of the grasp, R_WG, approach axis) of candidate ``index``; the roll is fixed (on
        :attr:`choice`) the first time a candidate is asked for, nearest the hand's ``R_WG_now``."""
        tracked = self._tracked(index)
        if tracked is not None:  # the same grasp, re-estimated: it moves, the hand keeps its orientation
            self.choice.candidate = tracked
            return tracked.position, self.choice.R_WG, self.choice.R_WG[:, 2].copy()
        g = self.grasp(index)
        if g is None:
            return None
        key = (g.label, index)
        if self.choice is None or self.choice.key != key:
            self.choice = GraspChoice(key, P.grasp_rotation(g.approach_axis, g.closing_axis, R_WG_now), g)
        return g.position, self.choice.R_WG, g.approach_axis

    def _tracked(self, index: int) -> P.GraspCandidate | None:
        """With ``grasp.antipodal.sticky_m`` (antipodal sampler): the candidate nearest the one this
        attempt chose, if still near enough; else None (choose by rank). Antipodal pairs re-rank
        as the cloud grows: followed by rank, the pre-grasp chased a new pair nearly every step
        and never settled."""
        a = self.cfg.grasp.antipodal
        c = self.choice
        if (self.cfg.grasp.sampler != "antipodal" or a.sticky_m is None or c is None or c.candidate is None
                or c.key[1] != index or not self.grasps):
            return None
        if FALLBACK_LABEL in c.candidate.label and FALLBACK_LABEL not in self.grasps[0].label:
            return None  # chosen on too few points: the sampler's own grasps replace it
        best, best_d = None, np.inf
        for g in self.grasps:
            cos = abs(float(np.dot(g.closing_axis, c.candidate.closing_axis)))
            d = float(np.linalg.norm(g.position - c.candidate.position))
            if d <= a.sticky_m and cos >= np.cos(a.nms_rad) and d < best_d:
                best, best_d = g, d
        return best

    def mark_touched(self) -> None:
        self.touched = True

    def forget_handle(self) -> None:
        """After letting go: the handle may have moved, so merge it afresh."""
        self.handle_points.reset()
        self.handle, self.grasps, self._unranked, self.touched = None, [], [], False
        self.handle_angle = self.progress if (self.kind == "door" and self.progress is not None) else 0.0

    def mark_at_limit(self) -> None:
        """The target stopped while being led: it is at its joint limit (the door counts as open)."""
        self.at_limit = True
