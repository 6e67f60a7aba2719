"""The cabinet policies' motions as tree leaves: reach a grasp, close, pull a drawer, swing or
push a door, let go, hold still. Each builder returns one leaf (or a small subtree) over the
policy's board and scene; the trees in :mod:`az_manipulator.policies.open_cabinet` compose them.

A leaf publishes a :class:`MotionCommand` (gripper targets for the whole-body IK, or a joint
target) and decides from perceived features only when it is done or has failed.
"""
from __future__ import annotations

import numpy as np
import py_trees
from scipy.spatial.transform import Rotation

from az_manipulator.behavior.leaves import NEVER, Condition, Do, GuardedAction, MotionCommand
from az_manipulator.policies.base import MotionsBase
from az_manipulator.planning.ik import GripperTarget, rotation_angle, vector_angle
from az_manipulator.policies import cabinet_features as F

SIDE = "right"  # the cabinet tasks' single arm
START_ARM_QPOS = (0.0, 0.0, 0.0, -1.5, 0.0, 3.0, 0.78)  # the arm's start pose (ms1-tasks.md)
HEIGHT_RANGE_M = (0.0, 1.6)  # the height actuator's range
IK_FAILURE_STREAK = 6  # a continuous motion whose IK fails this many steps running has failed
FINGERS_STILL_M = 5e-4  # finger opening changing less than this a step: the fingers have stopped


class CabinetMotions(MotionsBase):
    """Leaf builders bound to one policy (its board, scene, kinematics and config)."""

    @property
    def scene(self):
        return self.p.scene  # looked up per call: reset() builds a new scene

    def tcp(self) -> np.ndarray:
        return self.board.get("tcp")

    def target(self, pos, R, axis_only: bool = False, loose: float = 1.0, pos_tol: float | None = None) -> GripperTarget:
        """IK target with the config's tolerances times ``loose`` (``pos_tol`` overrides the position's)."""
        m = self.cfg.motion
        p_tol = m.pos_tol_m * loose if pos_tol is None else pos_tol
        if axis_only:
            return GripperTarget.approach(SIDE, pos, R[:, 2], p_tol, m.rot_tol_rad * loose)
        return GripperTarget(SIDE, np.asarray(pos, float), np.asarray(R, float), p_tol, m.rot_tol_rad * loose)

    def movable(self, arm_only: bool = False, yaw: bool | None = None) -> np.ndarray:
        """Joints the IK may move. ``arm_only``: base and height stay put (they are sluggish and
        overshoot; the arm is precise). The base yaw only where ``yaw`` (default: config) allows:
        its PID (kp 0.5, ki 0.2) turns slowly and overshoots, and every milliradian of it moves
        the hand ~1 mm at the arm's reach."""
        yaw = self.cfg.motion.yaw_free if yaw is None else yaw
        return self.p.kinematics.joint_mask(base=not arm_only, yaw=yaw and not arm_only, height=not arm_only)

    def reach_cmd(self, source: str, pos, R, fingers: str = "open", axis_only: bool = False,
                  loose: float = 1.0, arm_only: bool = False, yaw: bool | None = None) -> MotionCommand:
        options = {"movable": self.movable(arm_only, yaw)}
        return MotionCommand(source, (self.target(pos, R, axis_only, loose),), None, {SIDE: fingers}, options)

    @staticmethod
    def hold_cmd(source: str, q: np.ndarray, fingers: str) -> MotionCommand:
        return MotionCommand(source, (), np.asarray(q, float), {SIDE: fingers})

    def reached(self, pos, R=None, axis_only: bool = False, scale: float = 1.0, pos_m: float | None = None) -> bool:
        m = self.cfg.motion
        X = self.tcp()
        if np.linalg.norm(X[:3, 3] - pos) > (m.reached_pos_m * scale if pos_m is None else pos_m):
            return False
        if R is None:
            return True
        err = vector_angle(X[:3, 2], R[:, 2]) if axis_only else rotation_angle(X[:3, :3], R)
        return err <= m.reached_rot_rad * scale

    def step_toward(self, carrot: dict, pos: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The next target on the straight line (and shortest turn) to ``(pos, R)``: a carrot
        that starts at the TCP and advances at most one step of the configured Cartesian speeds
        a tick, and waits while the TCP lags more than a step behind. Small steps keep each IK
        answer next to the last, so the arm sweeps the path instead of jumping between
        postures; stepping the carrot, not the TCP, keeps IK slack from adding up along it.
        ``carrot``: the caller's state (empty at the start of a move)."""
        m, dt = self.cfg.motion, self.p.controller.config.dt_s
        X = self.tcp()
        if "pos" not in carrot:
            carrot["pos"], carrot["R"] = X[:3, 3].copy(), X[:3, :3].copy()
        step, max_turn = m.cartesian_speed_m_s * dt, m.cartesian_turn_rad_s * dt
        if np.linalg.norm(carrot["pos"] - X[:3, 3]) <= 2 * step:
            d = pos - carrot["pos"]
            dist = float(np.linalg.norm(d))
            carrot["pos"] = pos.copy() if dist <= step else carrot["pos"] + d * (step / dist)
            turn = Rotation.from_matrix(carrot["R"].T @ R).as_rotvec()
            angle = float(np.linalg.norm(turn))
            carrot["R"] = R.copy() if angle <= max_turn else \
                carrot["R"] @ Rotation.from_rotvec(turn * (max_turn / angle)).as_matrix()
        return carrot["pos"], carrot["R"]

    def holding(self) -> bool:
        """Pinch: the fingers stopped on the part. A hook closes fully behind a bar, so the
        width tells nothing there; slips show as the hand outrunning the link instead."""
        if self.cfg.grasp.style == "hook":
            return True
        return self.board.get("finger_width") >= self.cfg.motion.min_hold_width_m

    def ik_failing(self, state: dict) -> bool:
        """Counts consecutive IK failures of the node that owns ``state``."""
        result = self.board.get("ik_result", None)
        if result is not None and result is not state.get("last_result"):
            state["last_result"] = result
            state["ik_fail"] = 0 if result.success else state.get("ik_fail", 0) + 1
        return state.get("ik_fail", 0) >= IK_FAILURE_STREAK

    def grasp_index(self) -> int:
        return int(self.board.get("grasp_index", 0))

    # ------------------------------------------------------------------ perception gates
    def find_handle(self, name: str = "FindHandle") -> GuardedAction:
        """Wait (holding still) until the handle has been merged from enough points."""
        state = {}

        def start():
            state["q"] = self.held_target()

        def ready():
            s = self.scene
            if s.handle is None or not s.handle.ready or not s.grasps:
                return False
            return s.closed_ref is not None if s.kind == "drawer" else s.hinge is not None

        return GuardedAction(name, self.board, lambda: self.hold_cmd(name, state["q"], "open"), ready,
                             self.cfg.handle.never_seen_steps, on_start=start)

    # ------------------------------------------------------------------ grasping
    def _grasp_pose(self, state: dict):
        """(grasp position, rotation, approach) of the current candidate; the roll is fixed when
        the candidate is first used, so the wrist never flips between two equal choices."""
        g = self.scene.grasp(self.grasp_index())
        if g is None:
            return None
        key = (g.label, self.grasp_index())
        if state.get("key") != key or "R" not in state:
            state["key"] = key
            state["R"] = F.grasp_rotation(g.approach_axis, g.closing_axis, self.tcp()[:3, :3])
        return g.position, state["R"], g.approach_axis

    def nominal_seed(self, pos: np.ndarray) -> np.ndarray:
        """Where the robot would stand, at its current heading and with its start arm pose, to
        put the TCP at ``pos``: a natural posture for the IK to start from (a solve from a far
        start pose can end in a local minimum)."""
        kin, q = self.p.kinematics, self.q()
        seed = q.copy()
        seed[4:11] = START_ARM_QPOS
        seed[0:2] = 0.0
        seed[3] = 0.0
        tcp = kin.tcp_pose(seed, SIDE)[:3, 3]  # start arm, base at the origin with this heading
        seed[0:2] = pos[0:2] - tcp[0:2]
        seed[3] = float(np.clip(pos[2] - tcp[2], *HEIGHT_RANGE_M))
        return seed

    def plan_pregrasp(self, pos: np.ndarray, R: np.ndarray, back: float) -> np.ndarray | None:
        """Joint target for the pre-grasp pose with the base already where the grasp needs it.

        A whole-body solve for the pre-grasp pose alone stretches the arm (arm joints are the
        cheap ones), leaving no reach for the last ``back`` metres; and base and height overshoot,
        so the final approach must be the arm's. So: whole-body IK for the grasp pose fixes base
        and height, then an arm-only solve from there gives the pre-grasp posture.
        """
        kin = self.p.kinematics
        for seed in (self.q(), self.nominal_seed(pos)):
            grasp = kin.solve_ik(seed, [self.target(pos, R)], movable=self.movable())
            if not grasp.success:
                self.board.set("plan_failure", f"grasp pose: {grasp.failure}")
                continue
            pre = kin.solve_ik(grasp.q, [self.target(pos - R[:, 2] * back, R)], movable=self.movable(arm_only=True))
            if pre.success:
                return pre.q
            self.board.set("plan_failure", f"pre-grasp pose: {pre.failure}")
        return None

    def arm_target(self, pos: np.ndarray, R: np.ndarray, base_q: np.ndarray, pos_tol: float | None = None
                   ) -> np.ndarray | None:
        """Arm-only IK from where the base really is (the fast arm makes up the base's few
        millimetres of wobble), with base, yaw and height kept at ``base_q``'s planned values in
        the joint target (their PIDs keep steering there). Recorded on the board like the
        pipeline's own solves."""
        result = self.p.kinematics.solve_ik(self.q(), [self.target(pos, R, pos_tol=pos_tol)],
                                            movable=self.movable(arm_only=True))
        self.board.set("ik_result", result)
        if not result.success:
            return None
        q = result.q.copy()
        q[0:4] = base_q[0:4]
        return q

    def pregrasp(self, shared: dict) -> GuardedAction:
        name = "PreGrasp"
        back = self.cfg.grasp.pregrasp_m
        replan_m = self.cfg.motion.reached_pos_m / 2  # the merged handle still improves: follow it
        state: dict = {}

        def start():
            state.clear()

        def command():
            pose = self._grasp_pose(shared)
            if pose is None:
                return None
            pos, R, _ = pose
            if self.cfg.motion.grasp_arm_only:
                if "q" not in state or np.linalg.norm(pos - state["pos"]) > replan_m:
                    state["pos"], state["q"] = pos.copy(), self.plan_pregrasp(pos, R, back)
                    shared["base_plan"] = None if state["q"] is None else state["q"].copy()
                if state["q"] is None:
                    return None  # no posture reaches this grasp: the attempt fails, the next grasp is tried
                return self.hold_cmd(name, state["q"], "open")
            return self.reach_cmd(name, pos - R[:, 2] * back, R)

        def done():
            # Settled too: a base still coasting makes the straight approach wobble.
            pose = self._grasp_pose(shared)
            return (pose is not None and self.reached(pose[0] - pose[1][:, 2] * back, pose[1])
                    and self.board.get("tcp_speed") <= self.cfg.motion.settled_speed_m_s)

        return GuardedAction(name, self.board, command, done, self.cfg.tree.pregrasp_steps, on_start=start)

    def grasp(self, shared: dict) -> GuardedAction:
        """Straight in along the approach axis, at a bounded speed (a jump would knock the handle)."""
        name = "Grasp"
        state = {}
        step = self.cfg.motion.approach_speed_m_s * self.p.controller.config.dt_s

        def start():
            pose = self._grasp_pose(shared)
            state["pose"] = pose
            state["s"] = 0.0
            if pose is not None:
                shared["grasp"] = (pose[0].copy(), pose[1].copy())

        def command():
            if state["pose"] is None:
                return None
            pos, R, _ = state["pose"]
            state["s"] = min(state["s"] + step, self.cfg.grasp.pregrasp_m)
            waypoint = pos - R[:, 2] * (self.cfg.grasp.pregrasp_m - state["s"])
            base = shared.get("base_plan")
            if self.cfg.motion.grasp_arm_only and base is not None:
                q = self.arm_target(waypoint, R, base, pos_tol=self.cfg.motion.grasp_pos_tol_m)
                # An unreachable waypoint keeps the last target (the budget ends a hopeless approach).
                state["q"] = q if q is not None else state.get("q", self.held_target())
                return self.hold_cmd(name, state["q"], "open")
            return MotionCommand(name, (self.target(waypoint, R, pos_tol=self.cfg.motion.grasp_pos_tol_m),), None,
                                 {SIDE: "open"}, {"movable": self.movable()})

        node = None

        def done():
            # The whole approach issued, the TCP on the grasp and settled: closing on a moving
            # hand squeezes a round bar out of the finger pads. Near the end of the budget, close
            # on a roughly placed hand rather than give the attempt up.
            if state["pose"] is None or state["s"] < self.cfg.grasp.pregrasp_m:
                return False
            pos, R = state["pose"][0], state["pose"][1]
            settled = self.board.get("tcp_speed") <= self.cfg.motion.settled_speed_m_s
            if settled and self.reached(pos, R, pos_m=self.cfg.motion.grasp_pos_tol_m):
                return True
            return node.steps >= node.budget_steps - 1 and self.reached(pos, R)

        node = GuardedAction(name, self.board, command, done, self.cfg.tree.grasp_steps, on_start=start)
        return node

    def close_gripper(self) -> GuardedAction:
        name = "CloseGripper"
        m = self.cfg.motion
        state = {}

        def start():
            self.scene.mark_touched()
            state["q"] = self.held_target()
            state.pop("prev", None)

        node = None

        def done():
            # Closed = the fingers stopped (on the part, or shut behind a bar): what they hold is
            # judged on the final opening, not on one caught mid-stroke.
            width = self.board.get("finger_width")
            still = abs(width - state.get("prev", width + 1.0)) < FINGERS_STILL_M
            state["prev"] = width
            return node.steps >= m.close_steps and (still or node.steps >= m.close_steps + 3) and self.holding()

        def fail():
            if node.steps >= m.close_steps and not self.holding():
                return f"fingers closed on nothing (opening {self.board.get('finger_width') * 1000:.1f} mm)"
            return None

        node = GuardedAction(name, self.board, lambda: self.hold_cmd(name, state["q"], "close"), done,
                             m.close_steps + 4, fail_fn=fail, on_start=start)
        return node

    # ------------------------------------------------------------------ letting go
    def let_go(self, suffix: str = "") -> py_trees.behaviour.Behaviour:
        """Open the fingers and back off along the approach axis, then forget the (moved) handle.
        Nothing to do when the fingers never closed on the handle."""
        m = self.cfg.motion
        state = {}

        def start_open():
            state["q"] = self.held_target()

        opener = None
        opener = GuardedAction(f"OpenFingers{suffix}", self.board,
                               lambda: self.hold_cmd(f"OpenFingers{suffix}", state["q"], "open"),
                               lambda: opener.steps >= m.release_steps, m.release_steps + 1, on_start=start_open)

        def start_back():
            X = self.tcp()
            state["back"] = (X[:3, 3] - X[:3, 2] * m.backoff_m, X[:3, :3].copy())

        backer = None
        budget = 25
        backer = GuardedAction(f"BackOff{suffix}", self.board,
                               lambda: self.reach_cmd(f"BackOff{suffix}", *state["back"], loose=2.0),
                               # An unreachable back-off must not sink the attempt: time it out as done.
                               lambda: self.reached(*state["back"], scale=2.0) or backer.steps >= budget - 1,
                               budget, on_start=start_back)
        forget = Do(f"ForgetHandle{suffix}", lambda: self.scene.forget_handle())
        release = py_trees.composites.Sequence(f"Release{suffix}", memory=True, children=[opener, backer, forget])
        untouched = Condition(f"NothingHeld{suffix}", lambda: not self.scene.touched)
        return py_trees.composites.Selector(f"LetGo{suffix}", memory=True, children=[untouched, release])

    def refresh_handle(self) -> GuardedAction:
        """After letting go: merge the handle again before planning the next grasp."""
        node = self.find_handle("RefreshHandle")
        node.budget_steps = self.cfg.tree.find_handle_steps
        return node

    def hold_still(self, name: str = "HoldStill", fingers: str = "open") -> GuardedAction:
        """Keep every joint where it is (a moving robot would shake the link it just opened)."""
        state = {}

        def start():
            state["q"] = self.held_target()

        return GuardedAction(name, self.board, lambda: self.hold_cmd(name, state["q"], fingers), lambda: False,
                             NEVER, on_start=start)
