"""Whole-body inverse kinematics with Drake: base x, y, yaw, height and arm joints together.

A fresh ``InverseKinematics`` program per solve on the one plant and context of a
:class:`RobotModel`. Every answer is re-checked with forward kinematics: a solver that
reports success on a violated tolerance still gives ``success=False``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions

from az_manipulator.config import load_config
from az_manipulator.planning.robot_model import RobotModel, tcp_link
from az_manipulator.robot_geometry import BASE_XY, BASE_YAW, HEIGHT

APPROACH_AXIS = np.array([0.0, 0.0, 1.0])  # gripper approach direction in the TCP frame
LIMIT_SLACK = 1e-9  # numerical slack when re-checking joint limits


# Parameters: configs/ik.yaml is their one source (no defaults here, so nothing can drift).
@dataclass
class BodyDistanceConfig:
    link: str
    offset_m: list
    min_distance_m: float


@dataclass
class CostWeights:
    base_xy: float
    base_yaw: float
    height: float
    arm: float


@dataclass
class TargetCostWeights:
    position_per_m2: float
    rotation: float


@dataclass
class SnoptConfig:
    major_iterations_limit: int
    major_feasibility_tolerance: float
    major_optimality_tolerance: float


@dataclass
class IpoptConfig:
    max_iter: int
    tol: float


@dataclass
class StuckRetryConfig:
    min_error_fraction: float  # a solve that returned its own start this far (of tol) off the target ...
    tol_scale: float  # ... is solved again with the tolerances shrunk by this factor


@dataclass
class IKConfig:
    solver: str
    default_pos_tol_m: float
    default_rot_tol_rad: float
    solver_tol_margin: float
    yaw_window_rad: float
    body_distance: BodyDistanceConfig
    cost_weights: CostWeights
    target_cost: TargetCostWeights
    snopt: SnoptConfig
    ipopt: IpoptConfig
    stuck_retry: StuckRetryConfig

    @classmethod
    def load(cls, name: str = "ik") -> "IKConfig":
        return load_config(cls, name)


@dataclass(frozen=True, eq=False)  # eq=False: numpy fields make == ambiguous
class GripperTarget:
    """Where one gripper's TCP should go, in the world frame.

    ``rotation``: desired TCP orientation (3x3, columns = TCP axes in the world), or None for
    position only. ``axis_only``: constrain only the approach axis (TCP +z) to ``rotation[:, 2]``,
    leaving the roll about it free. ``free_about``: a TCP-frame unit axis (say (1, 0, 0), along a
    bar held across the fingers) the hand may turn about: only that axis is constrained (to
    ``rotation @ free_about``), the rest of ``rotation`` is a cost. Tolerances: ``pos_tol`` in
    metres (Euclidean), ``rot_tol`` in radians (rotation angle, or the axis angle when
    ``axis_only`` or ``free_about``); None means the config default.
    """
    side: str
    position: np.ndarray
    rotation: np.ndarray | None = None
    pos_tol: float | None = None
    rot_tol: float | None = None
    axis_only: bool = False
    free_about: np.ndarray | None = None

    def __post_init__(self):
        if np.shape(self.position) != (3,):
            raise ValueError(f"GripperTarget.position must have shape (3,), got {np.shape(self.position)}")
        if self.rotation is not None and np.shape(self.rotation) != (3, 3):
            raise ValueError(f"GripperTarget.rotation must be 3x3, got {np.shape(self.rotation)}")
        if self.axis_only and self.rotation is None:
            raise ValueError("GripperTarget.axis_only needs rotation (its column 2 is the approach axis)")
        if self.free_about is not None and (self.rotation is None or self.axis_only
                                            or not np.isclose(np.linalg.norm(self.free_about), 1.0)):
            raise ValueError(f"GripperTarget.free_about needs a rotation, no axis_only and a unit axis, "
                             f"got {self.free_about!r}")

    @staticmethod
    def approach(side: str, position, axis, pos_tol=None, rot_tol=None) -> "GripperTarget":
        """A target that only fixes the approach direction ``axis`` (world frame)."""
        axis = np.asarray(axis, float) / np.linalg.norm(axis)
        rotation = np.eye(3)
        rotation[:, 2] = axis  # only column 2 is read when axis_only
        return GripperTarget(side, np.asarray(position, float), rotation, pos_tol, rot_tol, axis_only=True)


@dataclass
class IKResult:
    success: bool
    q: np.ndarray | None  # action-order joint vector; None when the solver produced nothing usable
    failure: str | None  # which constraint failed, for logs
    solve_time_s: float
    errors: dict = field(default_factory=dict)  # e.g. {"right": {"pos_m": ..., "rot_rad": ...}}
    solver_status: str = ""  # the solver's own verdict, for logs


def rotation_angle(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle (rad) of the rotation taking ``R_a`` to ``R_b``."""
    c = (np.trace(R_a.T @ R_b) - 1.0) / 2.0
    return float(math.acos(min(1.0, max(-1.0, c))))


def vector_angle(a: np.ndarray, b: np.ndarray) -> float:
    c = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(math.acos(min(1.0, max(-1.0, c))))


class RobotKinematics:
    """Forward and inverse kinematics of the single- or dual-arm mobile panda."""

    def __init__(self, arms: str = "single", config: IKConfig | None = None):
        self.config = config or IKConfig.load()
        self.model = RobotModel(arms)
        self.arms = arms
        self.sides = self.model.sides
        self.nq = self.model.nq
        self.last_solution: np.ndarray | None = None
        self._solver, self._options = self._make_solver()
        body = self.config.body_distance
        self._body_frame = self.model.plant.GetFrameByName(body.link)
        self._body_offset = np.asarray(body.offset_m, float)
        self._weights = self._cost_weights()
        self._finger_idx = [self.model.index(n) for n in self.model.joint_names if "finger" in n]

    @property
    def solver_name(self) -> str:
        return self._solver.solver_id().name()

    # --- joints ----------------------------------------------------------------------------
    @property
    def joint_names(self) -> list[str]:
        return self.model.joint_names

    def joint_mask(self, base: bool = True, yaw: bool = True, height: bool = True,
                   sides: tuple[str, ...] | None = None) -> np.ndarray:
        """Which action-order joints IK may move. Fingers never: they are not kinematic targets."""
        mask = np.zeros(self.nq, bool)
        mask[BASE_XY] = base
        mask[BASE_YAW] = yaw
        mask[HEIGHT] = height
        for s in (self.sides if sides is None else sides):
            mask[self.model.arm_joint_indices(s)] = True
        return mask

    def _cost_weights(self) -> np.ndarray:
        w = self.config.cost_weights
        weights = np.full(self.nq, w.arm)
        weights[BASE_XY], weights[BASE_YAW], weights[HEIGHT] = w.base_xy, w.base_yaw, w.height
        return weights

    # --- forward kinematics ----------------------------------------------------------------
    def forward(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """World pose (4x4) of each gripper TCP, keyed by link name (``right_panda_hand_tcp``...)."""
        return self.model.forward(q)

    def tcp_pose(self, q: np.ndarray, side: str) -> np.ndarray:
        return self.forward(q)[tcp_link(side)]

    def body_point(self, q: np.ndarray) -> np.ndarray:
        """World position of the point the TCPs must keep away from."""
        X = self.model.frame_pose(q, self._body_frame.name())
        return X[:3, :3] @ self._body_offset + X[:3, 3]

    # --- inverse kinematics ----------------------------------------------------------------
    def solve_ik(self, q_current: np.ndarray, targets: list[GripperTarget], movable: np.ndarray | None = None,
                 min_body_distance: float | None = None, warm_start: str = "current") -> IKResult:
        """Joint targets that put each gripper on its target, near ``q_current``.

        ``movable``: boolean mask (action order) of the joints that may move, default all but
        the fingers (see :meth:`joint_mask`). ``min_body_distance``: metres between each TCP and
        the body point, default from config (0 disables). ``warm_start``: "current" or "last"
        (the previous solution of this instance, when there is one).
        """
        t0 = time.perf_counter()
        if warm_start not in ("current", "last"):
            raise ValueError(f"warm_start must be 'current' or 'last', got {warm_start!r}")
        q_current = np.asarray(q_current, float)
        if q_current.shape != (self.nq,):
            raise ValueError(f"q_current must have shape ({self.nq},), got {q_current.shape}")
        for t in targets:
            if t.side not in self.sides:
                raise ValueError(f"target side {t.side!r} not on a {self.arms}-arm robot {self.sides}")
        movable = self.joint_mask() if movable is None else np.asarray(movable, bool).copy()
        movable[self._finger_idx] = False
        d_min = self.config.body_distance.min_distance_m if min_body_distance is None else min_body_distance
        lower, upper = self._bounds(q_current, movable)
        guess = self.last_solution if warm_start == "last" and self.last_solution is not None else q_current
        guess = np.clip(guess, lower, upper)
        q_sol, result = self._solve(q_current, guess, targets, d_min, lower, upper, 1.0)
        if q_sol is None or not np.all(np.isfinite(q_sol)):
            status = result.get_solution_result().name
            return IKResult(False, None, f"solver status {status}: no finite solution", time.perf_counter() - t0,
                            solver_status=status)
        # Success is decided by our own FK re-check of every constraint, not by the solver's word:
        # a solver "success" outside tolerance fails, and an iterate that meets every
        # tolerance is usable even if the solver stopped short of optimality.
        violations, errors = self.check(q_sol, targets, d_min, lower, upper)
        retry = self.config.stuck_retry
        if np.allclose(q_sol, guess, atol=1e-9) and \
                max(errors[t.side]["pos_m"] / self._tols(t)[0] for t in targets) > retry.min_error_fraction:
            # SNOPT may declare a feasible starting point optimal although the pull towards the
            # target is far from met (seen: 1 cm off on a 2 cm tolerance, every step, so a
            # swinging door stalled). Tighter bounds make the start infeasible: it must move.
            q_tight, r_tight = self._solve(q_current, guess, targets, d_min, lower, upper, retry.tol_scale)
            if q_tight is not None and np.all(np.isfinite(q_tight)):
                v_tight, e_tight = self.check(q_tight, targets, d_min, lower, upper)
                if not v_tight:
                    q_sol, result, violations, errors = q_tight, r_tight, v_tight, e_tight
        status = result.get_solution_result().name
        ok = not violations
        if ok:
            self.last_solution = q_sol
        failure = None if ok else f"solver status {status}; " + "; ".join(violations)
        return IKResult(ok, q_sol if ok else None, failure, time.perf_counter() - t0, errors, status)

    def _solve(self, q_current: np.ndarray, guess: np.ndarray, targets: list[GripperTarget], d_min: float,
               lower: np.ndarray, upper: np.ndarray, tol_scale: float):
        """One solve; the targets' tolerances times ``tol_scale``. Returns (q or None, result)."""
        # The program evaluates its constraints in our one context rather than allocating its own.
        ik = InverseKinematics(self.model.plant, self.model.context, with_joint_limits=False)
        prog, q_var = ik.get_mutable_prog(), ik.q()
        prog.AddBoundingBoxConstraint(self.model.to_drake(lower), self.model.to_drake(upper), q_var)
        for t in targets:
            self._add_target(ik, t, tol_scale)
        if d_min > 0:
            for s in sorted({t.side for t in targets}):  # a fixed order: a set's follows PYTHONHASHSEED
                ik.AddPointToPointDistanceConstraint(self.model.tcp_frames[s], np.zeros(3), self._body_frame,
                                                     self._body_offset, d_min + 1e-4, 1e3)
        q_ref = self.model.to_drake(q_current)
        prog.AddQuadraticErrorCost(np.diag(self.model.to_drake(self._weights)), q_ref, q_var)
        result = self._solver.Solve(prog, self.model.to_drake(guess), self._options)
        q_sol = self.model.from_drake(result.GetSolution(q_var)) if result.get_x_val().size else None
        return q_sol, result

    def check(self, q: np.ndarray, targets: list[GripperTarget], d_min: float, lower: np.ndarray,
              upper: np.ndarray) -> tuple[list[str], dict]:
        """Every tolerance re-checked with FK; returns (violation messages, measured errors).
        ``lower``/``upper`` pin the joints that were not allowed to move to their current value."""
        violations, errors = [], {}
        poses = self.forward(q)
        for t in targets:
            X = poses[tcp_link(t.side)]
            pos_tol, rot_tol = self._tols(t)
            err = {"pos_m": float(np.linalg.norm(X[:3, 3] - np.asarray(t.position, float)))}
            if err["pos_m"] > pos_tol:
                violations.append(f"position error {err['pos_m']:.3f} m > tol {pos_tol} m on {t.side}")
            if t.rotation is not None:
                R = np.asarray(t.rotation, float)
                if t.axis_only or t.free_about is not None:
                    k = APPROACH_AXIS if t.axis_only else np.asarray(t.free_about, float)
                    err["axis_rad"] = vector_angle(X[:3, :3] @ k, R @ k)
                    if err["axis_rad"] > rot_tol:
                        violations.append(f"{'approach-' if t.axis_only else 'free '}axis error "
                                          f"{err['axis_rad']:.3f} rad > tol {rot_tol} rad on {t.side}")
                else:
                    err["rot_rad"] = rotation_angle(R, X[:3, :3])
                    if err["rot_rad"] > rot_tol:
                        violations.append(f"rotation error {err['rot_rad']:.3f} rad > tol {rot_tol} rad on {t.side}")
            if d_min > 0:
                err["body_distance_m"] = float(np.linalg.norm(X[:3, 3] - self.body_point(q)))
                if err["body_distance_m"] < d_min:
                    violations.append(f"TCP-body distance {err['body_distance_m']:.3f} m < min {d_min} m "
                                      f"on {t.side}")
            errors[t.side] = err
        out_of_range = np.flatnonzero((q < lower - LIMIT_SLACK) | (q > upper + LIMIT_SLACK))
        for i in out_of_range:
            violations.append(f"joint {self.joint_names[i]} = {q[i]:.4f} outside [{lower[i]:.4f}, {upper[i]:.4f}]")
        return violations, errors

    def _tols(self, t: GripperTarget) -> tuple[float, float]:
        pos = self.config.default_pos_tol_m if t.pos_tol is None else t.pos_tol
        rot = self.config.default_rot_tol_rad if t.rot_tol is None else t.rot_tol
        return pos, rot

    def _bounds(self, q_current: np.ndarray, movable: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint limits for the moving joints (yaw: a window about its current value), the current
        value for the rest (a fixed joint is not IK's to correct, even if slightly out of range)."""
        lower, upper = self.model.lower.copy(), self.model.upper.copy()
        yaw = self.model.index("root_z_rotation_joint")
        lower[yaw] = q_current[yaw] - self.config.yaw_window_rad
        upper[yaw] = q_current[yaw] + self.config.yaw_window_rad
        lower[~movable], upper[~movable] = q_current[~movable], q_current[~movable]
        return lower, upper

    def _add_target(self, ik: InverseKinematics, t: GripperTarget, tol_scale: float = 1.0) -> None:
        frame = self.model.tcp_frames[t.side]
        world = self.model.plant.world_frame()
        pos_tol, rot_tol = self._tols(t)
        margin = self.config.solver_tol_margin * tol_scale
        half = pos_tol * margin / math.sqrt(3.0)  # a box inside the tolerance ball
        p = np.asarray(t.position, float)
        ik.AddPositionConstraint(frame, np.zeros(3), world, p - half, p + half)
        # The cost to stay near q_current alone would park every answer on the tolerance's
        # edge; a pull towards the exact target keeps the usual error far inside it.
        cost = self.config.target_cost
        ik.AddPositionCost(world, p, frame, np.zeros(3), cost.position_per_m2 * np.eye(3))
        if t.rotation is None:
            return
        R = np.asarray(t.rotation, float)
        if t.axis_only:
            ik.AddAngleBetweenVectorsConstraint(world, R[:, 2], frame, APPROACH_AXIS, 0.0, rot_tol * margin)
        elif t.free_about is not None:  # that axis held, the turn about it only a cost
            k = np.asarray(t.free_about, float)
            ik.AddAngleBetweenVectorsConstraint(world, R @ k, frame, k, 0.0, rot_tol * margin)
            ik.AddOrientationCost(world, RotationMatrix(R), frame, RotationMatrix(), cost.rotation)
        else:
            ik.AddOrientationConstraint(world, RotationMatrix(R), frame, RotationMatrix(), rot_tol * margin)
            ik.AddOrientationCost(world, RotationMatrix(R), frame, RotationMatrix(), cost.rotation)

    def _make_solver(self):
        choice = self.config.solver
        options = SolverOptions()
        snopt, ipopt = SnoptSolver(), IpoptSolver()
        use_snopt = choice == "snopt" or (choice == "auto" and snopt.available() and snopt.enabled())
        if use_snopt:
            if not (snopt.available() and snopt.enabled()):
                raise RuntimeError("config asks for SNOPT, which this Drake build lacks")
            c, sid = self.config.snopt, snopt.solver_id()
            options.SetOption(sid, "Major iterations limit", int(c.major_iterations_limit))
            options.SetOption(sid, "Major feasibility tolerance", float(c.major_feasibility_tolerance))
            options.SetOption(sid, "Major optimality tolerance", float(c.major_optimality_tolerance))
            return snopt, options
        if choice not in ("auto", "ipopt"):
            raise ValueError(f"ik solver must be snopt, ipopt or auto, got {choice!r}")
        if not ipopt.available():
            raise RuntimeError("neither SNOPT nor IPOPT is available in this Drake build")
        c, sid = self.config.ipopt, ipopt.solver_id()
        options.SetOption(sid, "max_iter", int(c.max_iter))
        options.SetOption(sid, "tol", float(c.tol))
        options.SetOption(sid, "print_level", 0)
        return ipopt, options
