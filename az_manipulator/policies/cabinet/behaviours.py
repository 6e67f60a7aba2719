"""The cabinet policies' leaves, as py_trees behaviours: find the handle, reach a grasp, close,
let go, hold still (the motions that open the target: :mod:`.opening_behaviours`).

Each leaf publishes a :class:`~az_manipulator.behavior.leaves.MotionCommand` (gripper targets
for the whole-body IK, or a joint target) and decides from perceived features only when it is
done or has failed. It reads the episode (:class:`~.episode.CabinetEpisode`, one object on the
board) and the robot's features the policy writes each step; what it writes is declared.
"""
from __future__ import annotations

import numpy as np
import py_trees
from scipy.spatial.transform import Rotation

from az_manipulator.behavior.behaviours import BookkeepingBehaviour, ConditionBehaviour, MotionBehaviour
from az_manipulator.behavior.blackboard import FeatureBoard
from az_manipulator.behavior.leaves import NEVER, MotionCommand
from az_manipulator.behavior.retry import GRASP_INDEX_KEY
from az_manipulator.control.action import FingerOpening
from az_manipulator.planning.ik import GripperTarget, rotation_angle, vector_angle
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.episode import EPISODE_KEY, CabinetEpisode
from az_manipulator.robot_geometry import ARM, BASE_AND_HEIGHT, BASE_XY, HEIGHT, HEIGHT_RANGE_M, START_ARM_QPOS

SIDE = "right"  # the cabinet tasks' single arm
IK_FAILURE_STREAK = 6  # a continuous motion whose IK fails this many steps running has failed
FINGERS_STILL_M = 5e-4  # finger opening changing less than this a step: the fingers have stopped
FINGERS_MOVED_M = 0.003  # closing fingers this much narrower than when the close began have moved
WIDER_THAN_PART_M = 0.015  # closed fingers this much wider than the part's seen extent are not on it
UNJAM_AFTER_STEPS = 2  # the close command passes the 40 Hz filter in a step: by then they move
BACK_OFF_STEPS = 25  # budget of backing off after letting go

# Robot features the policy writes on the board every step (OpenCabinetPolicy.perceive).
Q, TCP, TCP_SPEED, FINGER_WIDTH = "q", "tcp", "tcp_speed", "finger_width"
IK_RESULT, PLAN_FAILURE = "ik_result", "plan_failure"


class CabinetRobot:
    """What the behaviours need of their policy besides the board: its kinematics, the control
    period and the joint target last sent (looked up per call: ``reset()`` renews them)."""

    def __init__(self, policy):
        self._policy = policy

    @property
    def kinematics(self):
        return self._policy.kinematics

    @property
    def dt_s(self) -> float:
        return self._policy.controller.config.dt_s

    def held_target(self, q: np.ndarray) -> np.ndarray:
        """Where the robot was last sent (not where it sagged to): the joint target to keep."""
        target = self._policy.q_target
        return (target if target is not None else q).copy()


class IkFailureStreak:
    """Consecutive IK failures seen by one behaviour: each new result on the board counts once.
    Kept over the behaviour's restarts, as the trees have always counted it."""

    def __init__(self):
        self.last_result = None
        self.failures = 0

    def count(self, result) -> None:
        if result is not None and result is not self.last_result:
            self.last_result = result
            self.failures = 0 if result.success else self.failures + 1

    @property
    def failing(self) -> bool:
        return self.failures >= IK_FAILURE_STREAK


class CabinetBehaviour:
    """Shorthands of every cabinet leaf: the episode, the robot's features, the config."""

    READS = (EPISODE_KEY, Q, TCP, TCP_SPEED, FINGER_WIDTH, IK_RESULT, GRASP_INDEX_KEY)

    cfg: CabinetPolicyConfig
    robot: CabinetRobot

    @property
    def episode(self) -> CabinetEpisode:
        return self.read(EPISODE_KEY)

    def q(self) -> np.ndarray:
        return self.read(Q)

    def X_WG(self) -> np.ndarray:
        """The gripper's (TCP's) pose in the world, 4x4."""
        return self.read(TCP)

    def held_target(self) -> np.ndarray:
        return self.robot.held_target(self.q())

    def grasp_index(self) -> int:
        return int(self.read(GRASP_INDEX_KEY, 0))

    def fingers_on_part(self, width_m: float) -> bool:
        """The fingers stopped ``width_m`` apart on a handle part that is not a round knob: a
        pinch, held by friction (closing behind a bar or round a knob's post holds by shape)."""
        e = self.episode
        return (width_m >= self.cfg.motion.min_hold_width_m and e.handle is not None
                and not e.handle.is_round(self.cfg.handle.round_ratio))

    def holding(self) -> bool:
        """Pinch: the fingers stopped on the part. A hook closes fully behind a bar, so the
        width tells nothing there; slips show as the hand outrunning the link instead."""
        return self.cfg.grasp.style == "hook" or self.fingers_on_something()

    def part_width_m(self) -> float | None:
        """The handle's seen extent across the chosen grasp's closing line (y or z of the closed
        front), or None. (The fingers may still be closing when the swing starts.)"""
        e = self.episode
        c = e.choice
        if e.handle is None or c is None or c.candidate is None:
            return None
        return e.handle.extent_across(c.candidate.closing_axis)

    def reaching_fingers(self, p_W_grasp: np.ndarray | None = None):
        """The fingers while reaching the chosen grasp: opened to its part plus a margin a side
        (:meth:`CabinetEpisode.finger_gap_m`), or fully ("open") without the margin or a choice,
        and fully while the TCP is within half the pre-grasp distance of ``p_W_grasp`` (leaving a
        grasp that failed, pre-shaped fingers caught the bar and dragged a drawer 0.36 open)."""
        e = self.episode
        c = e.choice
        if self.cfg.grasp.preshape_margin_m is None or c is None or c.candidate is None:
            return "open"
        if p_W_grasp is not None and \
                np.linalg.norm(self.X_WG()[:3, 3] - p_W_grasp) < self.cfg.grasp.pregrasp_m / 2:
            return "open"
        return FingerOpening(e.finger_gap_m(c.candidate.closing_axis))

    def fingers_on_something(self) -> bool:
        """The fingers stopped apart: on a part, not shut on nothing."""
        return self.read(FINGER_WIDTH) >= self.cfg.motion.min_hold_width_m


class CabinetMotion(CabinetBehaviour, MotionBehaviour):
    """A cabinet leaf that moves the robot; its commands are named after it."""

    def __init__(self, name: str, board: FeatureBoard, robot: CabinetRobot, cfg: CabinetPolicyConfig,
                 budget_steps: int):
        self.cfg, self.robot = cfg, robot
        super().__init__(name, board, budget_steps)

    # ------------------------------------------------------------------ targets and commands
    def target(self, p_W, R_WG, axis_only: bool = False, loose: float = 1.0,
               pos_tol: float | None = None, free_about: np.ndarray | None = None) -> GripperTarget:
        """IK target with the config's tolerances times ``loose`` (``pos_tol`` overrides the
        position's); ``free_about``: a TCP axis the hand may turn about (see GripperTarget)."""
        m = self.cfg.motion
        p_tol = m.pos_tol_m * loose if pos_tol is None else pos_tol
        if axis_only:
            return GripperTarget.approach(SIDE, p_W, R_WG[:, 2], p_tol, m.rot_tol_rad * loose)
        return GripperTarget(SIDE, np.asarray(p_W, float), np.asarray(R_WG, float), p_tol, m.rot_tol_rad * loose,
                             free_about=free_about)

    def movable(self, arm_only: bool = False, yaw: bool | None = None) -> np.ndarray:
        """Joints the IK may move. ``arm_only``: base and height stay put (they are sluggish and
        overshoot; the arm is precise). The base yaw only where ``yaw`` (default: config) allows:
        its PID (kp 0.5, ki 0.2) turns slowly and overshoots, and every milliradian of it moves
        the hand ~1 mm at the arm's reach."""
        yaw = self.cfg.motion.yaw_free if yaw is None else yaw
        return self.robot.kinematics.joint_mask(base=not arm_only, yaw=yaw and not arm_only, height=not arm_only)

    def reach_cmd(self, p_W, R_WG, fingers: str | FingerOpening = "open", axis_only: bool = False, loose: float = 1.0,
                  arm_only: bool = False, yaw: bool | None = None,
                  free_about: np.ndarray | None = None, pos_tol: float | None = None) -> MotionCommand:
        options = {"movable": self.movable(arm_only, yaw)}
        return MotionCommand(self.name, (self.target(p_W, R_WG, axis_only, loose, pos_tol, free_about),), None,
                             {SIDE: fingers}, options)

    def hold_cmd(self, q: np.ndarray, fingers: str | FingerOpening) -> MotionCommand:
        return MotionCommand(self.name, (), np.asarray(q, float), {SIDE: fingers})

    def reached(self, p_W, R_WG=None, axis_only: bool = False, scale: float = 1.0,
                pos_m: float | None = None) -> bool:
        m = self.cfg.motion
        X = self.X_WG()
        if np.linalg.norm(X[:3, 3] - p_W) > (m.reached_pos_m * scale if pos_m is None else pos_m):
            return False
        if R_WG is None:
            return True
        err = vector_angle(X[:3, 2], R_WG[:, 2]) if axis_only else rotation_angle(X[:3, :3], R_WG)
        return err <= m.reached_rot_rad * scale

    def step_toward(self, carrot: dict, p_W: np.ndarray, R_WG: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The next target on the straight line (and shortest turn) to ``(p_W, R_WG)``: a carrot
        that starts at the TCP and advances at most one step of the configured Cartesian speeds
        a tick, and waits while the TCP lags more than a step behind. Small steps keep each IK
        answer next to the last, so the arm sweeps the path instead of jumping between
        postures; stepping the carrot, not the TCP, keeps IK slack from adding up along it.
        ``carrot``: the move's state (empty at the start of a move)."""
        m, dt = self.cfg.motion, self.robot.dt_s
        X = self.X_WG()
        if "pos" not in carrot:
            carrot["pos"], carrot["R"] = X[:3, 3].copy(), X[:3, :3].copy()
        step, max_turn = m.cartesian_speed_m_s * dt, m.cartesian_turn_rad_s * dt
        if np.linalg.norm(carrot["pos"] - X[:3, 3]) <= 2 * step:
            d = p_W - carrot["pos"]
            dist = float(np.linalg.norm(d))
            carrot["pos"] = p_W.copy() if dist <= step else carrot["pos"] + d * (step / dist)
            turn = Rotation.from_matrix(carrot["R"].T @ R_WG).as_rotvec()
            angle = float(np.linalg.norm(turn))
            carrot["R"] = R_WG.copy() if angle <= max_turn else \
                carrot["R"] @ Rotation.from_rotvec(turn * (max_turn / angle)).as_matrix()
        return carrot["pos"], carrot["R"]


# ====================================================================== holding still, perception gates
class HoldStill(CabinetMotion):
    """Keep every joint where it was sent (a moving robot would shake the link it just opened).
    Never done: it holds until the episode ends."""

    def __init__(self, name: str, board, robot, cfg, fingers: str = "open", budget_steps: int = NEVER,
                 where_it_is: bool = False):
        """``where_it_is``: hold the joints where they are, not where they were last sent (a target
        led ahead of a door pulls on into its stop)."""
        super().__init__(name, board, robot, cfg, budget_steps)
        self.fingers, self.where_it_is = fingers, where_it_is
        self.q_hold: np.ndarray | None = None

    def start(self) -> None:
        self.q_hold = self.q().copy() if self.where_it_is else self.held_target()

    def done(self) -> bool:
        return False

    def command(self) -> MotionCommand:
        return self.hold_cmd(self.q_hold, self.fingers)


class FindHandle(HoldStill):
    """Hold still until the handle has been merged from enough points, has grasp candidates, and
    the closed front's reference is known (``RefreshHandle``: the same after letting go)."""

    def __init__(self, name: str, board, robot, cfg, budget_steps: int):
        super().__init__(name, board, robot, cfg, "open", budget_steps)

    def done(self) -> bool:
        return self.episode.references_ready()


class LookCloser(FindHandle):
    """:class:`FindHandle` that looks again from nearer when the handle is too small to see.

    After ``look.wait_steps`` with fewer than ``look.min_points`` merged handle points (a knob
    1.7 m away covers 1-3 pixels: enough to count as "in view", too few for its extent or a
    grasp), the base drives straight towards the target link's centroid until it is
    ``look.distance_m`` from it, arm and yaw held, and merges ``look.settle_steps`` more steps
    there. Points are merged in the world frame, so what was seen on the way counts too."""

    def __init__(self, name: str, board, robot, cfg, budget_steps: int):
        super().__init__(name, board, robot, cfg, budget_steps)
        self.p_W_goal: np.ndarray | None = None  # base x, y to look from; None: looking from here
        self.decided = False
        self.settled = 0  # steps merged since the base arrived

    def start(self) -> None:
        super().start()
        self.p_W_goal, self.decided, self.settled = None, False, 0

    def observe(self) -> None:
        look, e = self.cfg.look, self.episode
        if not self.decided and self.steps >= look.wait_steps:
            self.decided = True
            link = e.face_points.points
            if len(e.handle_points) < look.min_points and len(link):
                self.p_W_goal = self._viewpoint(link[:, :2].mean(axis=0))
        if self.p_W_goal is not None and np.linalg.norm(self.q()[BASE_XY] - self.p_W_goal) <= look.reached_m:
            self.settled += 1

    def _viewpoint(self, p_W_link: np.ndarray) -> np.ndarray | None:
        """Base x, y ``distance_m`` short of the link on the line from the base; None if nearer already."""
        p_W_base = self.q()[BASE_XY]
        to_link = p_W_link - p_W_base
        dist = float(np.linalg.norm(to_link))
        if dist <= self.cfg.look.distance_m + self.cfg.look.reached_m:
            return None
        return p_W_link - to_link / dist * self.cfg.look.distance_m

    def done(self) -> bool:
        if not self.episode.references_ready():
            return False
        if len(self.episode.handle_points) >= self.cfg.look.min_points:
            return True
        if self.p_W_goal is None:  # nowhere nearer to look from: as FindHandle
            return self.decided
        return self.settled >= self.cfg.look.settle_steps

    def command(self) -> MotionCommand:
        if self.p_W_goal is None:
            return super().command()
        q = self.q_hold.copy()
        q[BASE_XY] = self.p_W_goal
        return self.hold_cmd(q, self.fingers)


class NothingHeld(CabinetBehaviour, ConditionBehaviour):
    """The fingers have not closed on the handle since it was last merged."""

    def holds(self) -> bool:
        return not self.episode.touched


class ForgetHandle(CabinetBehaviour, BookkeepingBehaviour):
    """After letting go: the handle may have moved, so it is merged afresh."""

    def apply(self) -> None:
        self.episode.forget_handle()


# ====================================================================== grasping
class PreGrasp(CabinetMotion):
    """Reach the pre-grasp pose, ``pregrasp_m`` back along the candidate's approach axis, and
    settle there. With ``grasp_arm_only``, the whole-body plan fixes base and height for the
    grasp itself (:attr:`CabinetEpisode.base_plan`) and the robot goes to that joint target."""

    WRITES = (PLAN_FAILURE,)

    def __init__(self, name: str, board, robot, cfg):
        super().__init__(name, board, robot, cfg, cfg.tree.pregrasp_steps)
        self.back_m = cfg.grasp.pregrasp_m
        self.replan_m = cfg.motion.reached_pos_m / 2  # the merged handle still improves: follow it
        self.pose = None  # this tick's (p_W, R_WG, approach) of the candidate
        self.planned_for: tuple[np.ndarray, np.ndarray] | None = None  # grasp pose the plan was made for
        self.plan: np.ndarray | None = None
        self.still_steps = 0  # ticks in a row the TCP has been still short of the pre-grasp pose
        self.rebased = False  # the plan was made again from where the stalled base stands

    def start(self) -> None:
        self.planned_for = self.plan = None
        self.still_steps, self.rebased = 0, False

    def observe(self) -> None:
        # The first look at a candidate fixes its wrist roll (episode.choice).
        self.pose = self.episode.choose_grasp(self.grasp_index(), self.X_WG()[:3, :3])
        still = self.read(TCP_SPEED, np.inf) <= self.cfg.motion.blocked_speed_m_s
        self.still_steps = self.still_steps + 1 if still and self.pose is not None and not self.at_pose() else 0

    def at_pose(self) -> bool:
        p_W, R_WG, _ = self.pose
        return self.reached(p_W - R_WG[:, 2] * self.back_m, R_WG)

    def stalled(self) -> bool:
        """Still for ``motion.pregrasp_stall_steps`` short of the pose: it will get no closer."""
        n = self.cfg.motion.pregrasp_stall_steps
        return 0 < n <= self.still_steps

    def done(self) -> bool:
        # Settled too: a base still coasting makes the straight approach wobble.
        if self.pose is None:
            return False
        return self.at_pose() and self.read(TCP_SPEED) <= self.cfg.motion.settled_speed_m_s

    def failure(self) -> str | None:
        # Stalled again after the plan was made from where the base stood: the hand is held
        # off the pose (fingers on a neighbour's handle); the next attempt, not the budget.
        if not (self.rebased and self.stalled()):
            return None
        p_W, R_WG, _ = self.pose
        short = float(np.linalg.norm(self.X_WG()[:3, 3] - (p_W - R_WG[:, 2] * self.back_m)))
        return f"stalled {short * 100:.1f} cm short of the pre-grasp pose"

    def command(self) -> MotionCommand | None:
        if self.pose is None:
            return None
        p_W, R_WG, _ = self.pose
        if self.cfg.motion.grasp_arm_only:
            if self.stalled() and self.plan is not None:
                # The base stopped short of its plan (its yaw PID creeps the last 0.01 rad, ~1 cm at
                # the hand): plan the arm from where the base is, which the Grasp then keeps.
                self.rebased, self.still_steps = True, 0
                self.plan = self.plan_from_here(p_W, R_WG)
                self.episode.base_plan = None if self.plan is None else self.plan.copy()
                if self.plan is None:
                    return None
            elif self.plan_stale(p_W, R_WG):
                self.planned_for, self.plan = (p_W.copy(), R_WG.copy()), self.plan_pregrasp(p_W, R_WG, self.back_m)
                self.episode.base_plan = None if self.plan is None else self.plan.copy()
            if self.plan is None:
                return None  # no posture reaches this grasp: the attempt fails, the next grasp is tried
            return self.hold_cmd(self.plan, self.reaching_fingers(p_W))
        return self.reach_cmd(p_W - R_WG[:, 2] * self.back_m, R_WG, fingers=self.reaching_fingers(p_W))

    def plan_stale(self, p_W: np.ndarray, R_WG: np.ndarray) -> bool:
        """No plan yet, or the grasp moved ``replan_m`` or turned ``motion.replan_rot_rad`` since
        (a re-estimated handle can swap which way the fingers close: a plan for the old roll,
        90 deg off, was never "reached" and spent the 70-step budget)."""
        if self.planned_for is None:
            return True
        p0, R0 = self.planned_for
        turn = self.cfg.motion.replan_rot_rad
        return bool(np.linalg.norm(p_W - p0) > self.replan_m or (turn > 0 and rotation_angle(R_WG, R0) > turn))

    def plan_from_here(self, p_W: np.ndarray, R_WG: np.ndarray) -> np.ndarray | None:
        """Arm-only joint target for the pre-grasp pose with base and height where they are (and
        the grasp pose reachable from there, as the Grasp's arm-only approach needs)."""
        kin = self.robot.kinematics
        for pose in (p_W, p_W - R_WG[:, 2] * self.back_m):
            result = kin.solve_ik(self.q(), [self.target(pose, R_WG)], movable=self.movable(arm_only=True))
            if not result.success:
                self.keys.set(PLAN_FAILURE, f"pre-grasp from where the base stalled: {result.failure}", overwrite=True)
                return None
        return result.q

    def nominal_seed(self, p_W: np.ndarray) -> np.ndarray:
        """Where the robot would stand, at its current heading and with its start arm pose, to
        put the TCP at ``p_W``: a natural posture for the IK to start from (a solve from a far
        start pose can end in a local minimum)."""
        kin, q = self.robot.kinematics, self.q()
        seed = q.copy()
        seed[ARM[SIDE]] = START_ARM_QPOS
        seed[BASE_XY] = 0.0
        seed[HEIGHT] = 0.0
        p_W_tcp = kin.tcp_pose(seed, SIDE)[:3, 3]  # start arm, base at the origin with this heading
        seed[BASE_XY] = p_W[:2] - p_W_tcp[:2]  # x, y of two points
        seed[HEIGHT] = float(np.clip(p_W[2] - p_W_tcp[2], *HEIGHT_RANGE_M))
        return seed

    def plan_pregrasp(self, p_W: np.ndarray, R_WG: np.ndarray, back: float) -> np.ndarray | None:
        """Joint target for the pre-grasp pose with the base already where the grasp needs it.

        A whole-body solve for the pre-grasp pose alone stretches the arm (arm joints are the
        cheap ones), leaving no reach for the last ``back`` metres; and base and height overshoot,
        so the final approach must be the arm's. So: whole-body IK for the grasp pose fixes base
        and height, then an arm-only solve from there gives the pre-grasp posture.
        """
        kin = self.robot.kinematics
        for seed in (self.q(), self.nominal_seed(p_W)):
            grasp = kin.solve_ik(seed, [self.target(p_W, R_WG)], movable=self.movable())
            if not grasp.success:
                self.keys.set(PLAN_FAILURE, f"grasp pose: {grasp.failure}", overwrite=True)
                continue
            pre = kin.solve_ik(grasp.q, [self.target(p_W - R_WG[:, 2] * back, R_WG)],
                               movable=self.movable(arm_only=True))
            if pre.success:
                return pre.q
            self.keys.set(PLAN_FAILURE, f"pre-grasp pose: {pre.failure}", overwrite=True)
        return None


class ApproachRamp:
    """A waypoint that starts ``back_m`` behind a pose along its approach axis and advances
    ``step_m`` a tick until it is on the pose: a straight-in approach at a bounded speed."""

    def __init__(self, step_m: float, back_m: float):
        self.step_m, self.back_m = step_m, back_m
        self.s_m = 0.0  # how far along the approach the waypoint has gone

    def reset(self) -> None:
        self.s_m = 0.0

    @property
    def issued(self) -> bool:
        """The whole approach has been issued (the waypoint is on the pose)."""
        return self.s_m >= self.back_m

    def next(self, p_W: np.ndarray, R_WG: np.ndarray) -> np.ndarray:
        self.s_m = min(self.s_m + self.step_m, self.back_m)
        return p_W - R_WG[:, 2] * (self.back_m - self.s_m)


class Grasp(CabinetMotion):
    """Straight in along the approach axis, at a bounded speed (a jump would knock the handle).
    Hands the grasp pose it went for on to the opening motions (:attr:`CabinetEpisode.X_WG_grasp`)."""

    WRITES = (IK_RESULT,)

    def __init__(self, name: str, board, robot, cfg):
        super().__init__(name, board, robot, cfg, cfg.tree.grasp_steps)
        self.ramp = ApproachRamp(cfg.motion.approach_speed_m_s * robot.dt_s, cfg.grasp.pregrasp_m)
        self.pose = None  # (p_W, R_WG, approach) frozen for the attempt
        self.still_steps = 0  # ticks in a row the TCP has been still since the whole approach was issued
        self.q_arm: np.ndarray | None = None  # the last reachable arm-only target

    def start(self) -> None:
        self.pose = self.episode.choose_grasp(self.grasp_index(), self.X_WG()[:3, :3])
        self.ramp.reset()
        self.still_steps = 0
        if self.pose is not None:
            self.episode.X_WG_grasp = (self.pose[0].copy(), self.pose[1].copy())

    def observe(self) -> None:
        super().observe()
        still = self.ramp.issued and self.read(TCP_SPEED) <= self.cfg.motion.blocked_speed_m_s
        self.still_steps = self.still_steps + 1 if still else 0

    def done(self) -> bool:
        # The whole approach issued, the TCP on the grasp and settled: closing on a moving
        # hand squeezes a round bar out of the finger pads. Near the end of the budget, close
        # on a roughly placed hand rather than give the attempt up.
        if self.pose is None or not self.ramp.issued:
            return False
        m = self.cfg.motion
        p_W, R_WG = self.pose[0], self.pose[1]
        speed = self.read(TCP_SPEED)
        if speed <= m.settled_speed_m_s and self.reached(p_W, R_WG, pos_m=m.grasp_pos_tol_m):
            return True
        # Stopped short and still (blocked: the palm on a deep grip's front): it will get no closer.
        blocked = 0 < m.blocked_steps <= self.still_steps
        return (blocked or self.steps >= self.budget_steps - 1) and self.reached(p_W, R_WG)

    def off_line_m(self) -> float:
        """How far the TCP is from the straight approach line into the grasp pose."""
        p_W, R_WG = self.pose[0], self.pose[1]
        d = self.X_WG()[:3, 3] - p_W
        a = R_WG[:, 2]
        return float(np.linalg.norm(d - np.dot(d, a) * a))

    def failure(self) -> str | None:
        # An IK answer far from the last posture swings the hand off its line on the way there
        # (a hand dove 11 cm below a bar and met it); such an attempt would spend its budget.
        limit = self.cfg.motion.grasp_max_off_line_m
        if limit <= 0 or self.pose is None:
            return None
        off = self.off_line_m()
        return f"the hand left its approach line by {off * 100:.1f} cm" if off > limit else None

    def command(self) -> MotionCommand | None:
        if self.pose is None:
            return None
        m = self.cfg.motion
        p_W, R_WG, _ = self.pose
        waypoint = self.ramp.next(p_W, R_WG)
        base = self.episode.base_plan
        if m.grasp_arm_only and base is not None:
            q = self.arm_target(waypoint, R_WG, base, pos_tol=m.grasp_pos_tol_m)
            # An unreachable waypoint keeps the last target (the budget ends a hopeless approach).
            if q is not None:
                self.q_arm = q
            elif self.q_arm is None:
                self.q_arm = self.held_target()
            return self.hold_cmd(self.q_arm, self.reaching_fingers())
        return MotionCommand(self.name, (self.target(waypoint, R_WG, pos_tol=m.grasp_pos_tol_m),), None,
                             {SIDE: self.reaching_fingers()}, {"movable": self.movable()})

    def arm_target(self, p_W: np.ndarray, R_WG: np.ndarray, base_q: np.ndarray,
                   pos_tol: float | None = None) -> np.ndarray | None:
        """Arm-only IK from where the base really is (the fast arm makes up the base's few
        millimetres of wobble), with base, yaw and height kept at ``base_q``'s planned values in
        the joint target (their PIDs keep steering there). Recorded on the board like the
        pipeline's own solves."""
        result = self.robot.kinematics.solve_ik(self.q(), [self.target(p_W, R_WG, pos_tol=pos_tol)],
                                                movable=self.movable(arm_only=True))
        self.keys.set(IK_RESULT, result, overwrite=True)
        if not result.success:
            return None
        q = result.q.copy()
        q[BASE_AND_HEIGHT] = base_q[BASE_AND_HEIGHT]
        return q


class CloseGripper(CabinetMotion):
    """Close the fingers where the hand is; done once they stopped (on the part, or shut behind
    a bar), failed when they closed on nothing (pinch). Marks the handle touched: it is no longer
    merged until let go."""

    def __init__(self, name: str, board, robot, cfg):
        m = cfg.motion
        # Fingers freed from the front late close from there: the back-off's steps, and as many to close.
        unjam_steps = int(np.ceil(m.unjam_m / m.unjam_step_m)) if m.unjam_dragging and m.unjam_step_m > 0 else 0
        super().__init__(name, board, robot, cfg, m.close_steps + 4 + 2 * unjam_steps)
        self.q_hold: np.ndarray | None = None
        self.prev_width: float | None = None
        self.still = False  # the finger opening changed less than FINGERS_STILL_M since the last tick
        self.closed_m = 0.0  # how much narrower the opening got since the last tick
        self.width0_m = 0.0  # finger opening when the close began
        self.X_WG0: np.ndarray | None = None  # the hand then
        self.backed_m = 0.0  # how far the hand has backed off to free stuck fingertips

    def start(self) -> None:
        self.episode.mark_touched()
        self.q_hold = self.held_target()
        self.prev_width = None
        self.closed_m = 0.0
        self.width0_m, self.X_WG0, self.backed_m = self.read(FINGER_WIDTH), self.X_WG().copy(), 0.0

    def jammed(self) -> bool:
        """The fingers have not started closing although commanded to: their tips are stuck. With
        ``unjam_dragging``, also fingers stopped or creeping shut (slower than a free close's
        FINGERS_MOVED_M a step) well wider than the handle once ``close_steps`` are over: their
        tips drag on the front."""
        width, m = self.read(FINGER_WIDTH), self.cfg.motion
        if self.steps >= UNJAM_AFTER_STEPS and width > self.width0_m - FINGERS_MOVED_M:
            return True
        if not m.unjam_dragging or self.steps < m.close_steps or self.closed_m >= FINGERS_MOVED_M:
            return False
        part = self.part_width_m()
        return part is not None and width > part + WIDER_THAN_PART_M

    def unjamming(self) -> bool:
        return self.jammed() and self.backed_m < self.cfg.motion.unjam_m

    def observe(self) -> None:
        width = self.read(FINGER_WIDTH)
        self.still = self.prev_width is not None and abs(width - self.prev_width) < FINGERS_STILL_M
        self.closed_m = (self.prev_width - width) if self.prev_width is not None else 0.0
        self.prev_width = width

    def done(self) -> bool:
        # What they hold is judged on the final opening, not on one caught mid-stroke.
        m = self.cfg.motion
        mid_stroke = m.unjam_dragging and self.closed_m >= FINGERS_MOVED_M  # freed, closing at full speed
        settled = self.still or (self.steps >= m.close_steps + 3 and not mid_stroke)
        return self.steps >= m.close_steps and settled and self.holding() and not self.unjamming()

    def failure(self) -> str | None:
        if self.steps >= self.cfg.motion.close_steps and not self.holding():
            return f"fingers closed on nothing (opening {self.read(FINGER_WIDTH) * 1000:.1f} mm)"
        return None

    def command(self) -> MotionCommand:
        m = self.cfg.motion
        if self.unjamming():  # back off along the approach, a step at a time, arm only
            self.backed_m = min(self.backed_m + m.unjam_step_m, m.unjam_m)
            X = self.X_WG0
            return self.reach_cmd(X[:3, 3] - X[:3, 2] * self.backed_m, X[:3, :3], "close", arm_only=True)
        return self.hold_cmd(self.q_hold, "close")  # moving, or never stuck: close where the grasp put them


# ====================================================================== letting go
class OpenFingers(HoldStill):
    """Open the fingers where the hand is, for ``release_steps``."""

    def __init__(self, name: str, board, robot, cfg):
        super().__init__(name, board, robot, cfg, "open", cfg.motion.release_steps + 1)

    def done(self) -> bool:
        return self.steps >= self.cfg.motion.release_steps


class BackOff(CabinetMotion):
    """Retreat ``backoff_m`` along -approach from where the hand is. An unreachable back-off
    must not sink the attempt: at the end of its budget it counts as done."""

    def __init__(self, name: str, board, robot, cfg):
        super().__init__(name, board, robot, cfg, BACK_OFF_STEPS)
        self.goal = None  # (p_W, R_WG)

    def start(self) -> None:
        X = self.X_WG()
        self.goal = (X[:3, 3] - X[:3, 2] * self.cfg.motion.backoff_m, X[:3, :3].copy())

    def done(self) -> bool:
        return self.reached(*self.goal, scale=2.0) or self.steps >= self.budget_steps - 1

    def command(self) -> MotionCommand:
        return self.reach_cmd(*self.goal, loose=2.0)


def let_go(board, robot, cfg, suffix: str = "") -> py_trees.behaviour.Behaviour:
    """Open the fingers and back off, then forget the (moved) handle; nothing to do when the
    fingers never closed on the handle."""
    release = py_trees.composites.Sequence(f"Release{suffix}", memory=True, children=[
        OpenFingers(f"OpenFingers{suffix}", board, robot, cfg), BackOff(f"BackOff{suffix}", board, robot, cfg),
        ForgetHandle(f"ForgetHandle{suffix}", board)])
    return py_trees.composites.Selector(f"LetGo{suffix}", memory=True,
                                        children=[NothingHeld(f"NothingHeld{suffix}", board), release])

