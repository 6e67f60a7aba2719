"""Privileged scripted oracle for OpenCabinetDrawer-v0 and OpenCabinetDoor-v0.

It exists to show that the rebuilt cabinet tasks are solvable. It lives on the simulation side
and reads the simulator's state (the exact handle geometry from the generator's spec, link and
joint poses, the target joint's damping, robot joints), but acts only through the task's normal
13-dim action: no teleporting, no setting joints, no physics changes. Policies must never
import it.

Phases (``behavior_state``):
  approach  whole-body IK for a pre-grasp pose 10 cm out along the grasp's approach axis;
            drive there with all joints moving together (one straight line in joint space)
  pregrasp  straight insertion along the approach axis, one IK waypoint per step
  grasp     fingers close: behind a bar or knob (a hook grasp: pulling presses the handle
            against the finger pads) or on an edge-pull plate (a pinch: friction only)
  pull      a commanded joint value advances at the pull speed, on a short leash ahead of the
            TCP; the TCP target is the grasp carried along the joint's motion (a straight line
            for a drawer, the arc about the hinge for a door), whole-body IK every step
  hold      zero velocities, fingers closed, so the link stays static for the success hold
  regrip    a pinch whose pads crept along the plate opens, moves back to its planned hold
            and closes again (the link stays where it is meanwhile)
  release   fingers open after a slip, a failed grasp or repeated IK failures ...
  retreat   ... and the TCP backs straight out along its approach axis, then approach again
A pinch holds only what friction between the pads gives (the finger drives squeeze with about
7 N at a 15 mm plate), so a pinched handle moves no faster than keeps the joint's damping force
within that: the oracle reads the joint's damping from the simulator.
Joint targets are tracked with a P controller, PI while pulling (``tracking.py``).
Every failure is recorded in ``failure_reason`` (the latest one; never cleared within an
episode; all failures and retries in ``events``) and answered by a shorter IK step, a re-plan
or a regrasp.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from az_manipulator.config import load_config
from az_manipulator.control.settings import ControlConfig
from az_manipulator.planning.ik import GripperTarget, RobotKinematics, rotation_angle
from az_manipulator.planar import wrap_angle
from az_manipulator.planning.robot_model import tcp_link
from az_manipulator.robot_geometry import BASE_XY, BASE_YAW, FINGERS, HEIGHT, HEIGHT_RANGE_M

from .. import contract as C
from ..objects import splits
from .handle_grasp import HandleGrasp, handle_grasps
from .joint_motion import LinkMotion, pose_matrix
from .tracking import CoordinatedTracker, gain_vector
from ..single import only

TASK_KINDS = {"OpenCabinetDrawer-v0": "drawer", "OpenCabinetDoor-v0": "door"}
SIDE = "right"
SQUEEZE = None  # finger command while holding: closed as far as they go (action -1)


@dataclass
class IKTolerances:
    pos_tol_m: float
    rot_tol_rad: float


@dataclass
class GraspConfig:
    pregrasp_distance_m: float
    finger_clearance_m: float
    hook_clearance_m: float
    tip_clearance_m: float
    close_steps: int
    max_close_steps: int
    fingers_settled_m: float
    hook_check_margin_m: float


@dataclass
class ApproachConfig:
    arrive_pos_tol_m: float
    arrive_rot_tol_rad: float
    arrive_speed_m_s: float
    insert_step_m: float
    settle_pos_tol_m: float
    max_settle_steps: int
    max_approach_steps: int


@dataclass
class PullConfig:
    speed_m_s: float
    leash_m: float
    pinch_friction_budget: float
    pinch_max_speed_m_s: float
    pinch_slide_per_step_m: float
    pinch_min_speed_factor: float
    pinch_regrip_slide_m: float
    pinch_rotation_lead: float
    ramp_steps: int
    goal_fraction: float
    done_fraction: float
    slip_distance_m: float
    max_ik_failures: int
    release_steps: int


@dataclass
class TrackingConfig:
    kp_base: float
    kp_yaw: float
    kp_height: float
    kp_arm: float
    ki_base: float
    ki_yaw: float
    ki_height: float
    ki_arm: float
    integral_share: float
    speed_fraction: float


@dataclass
class OracleCabinetConfig:
    ik: IKTolerances
    grasp: GraspConfig
    approach: ApproachConfig
    pull: PullConfig
    tracking: TrackingConfig

    @classmethod
    def load(cls, name: str = "oracle_cabinet") -> "OracleCabinetConfig":
        return load_config(cls, name)


@lru_cache(maxsize=64)
def cabinet_spec(model_id: str):
    """The generator's spec of a registry cabinet (exact handle geometry)."""
    return splits.generate(splits.get_model(model_id))


def translated(T: np.ndarray, offset_world: np.ndarray) -> np.ndarray:
    out = T.copy()
    out[:3, 3] = T[:3, 3] + offset_world
    return out


def pose_errors(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """(position distance in m, rotation angle in rad) between two 4x4 poses."""
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])), rotation_angle(T_a[:3, :3], T_b[:3, :3])


@dataclass
class _Plan:
    """The state that the phases of one grasp attempt share."""

    grasp: HandleGrasp | None = None
    q_goal: np.ndarray | None = None  # joint target being tracked
    # Straight TCP moves (insertion, regrip, retreat) run from line_from to line_to; the approach
    # aims at line_from, the pre-grasp pose.
    line_from: np.ndarray | None = None
    line_to: np.ndarray | None = None
    waypoint: int = 0
    n_waypoints: int = 0
    phase_steps: int = 0
    tcp_in_link: np.ndarray | None = None  # where the TCP holds the link, once it does
    ik_failures: int = 0
    last_offset: float | None = None  # TCP ahead of the held point along the motion, last step
    speed_factor: float = 1.0  # a pinch's brake while its pads slide
    q_cmd: float | None = None  # pull: the joint value the TCP is being led to
    last_opening: float | None = None  # grasp: finger opening at the previous step


class CabinetOracle:
    """``CabinetOracle(env_name)``; the evaluator calls ``bind_env(env.unwrapped)`` after each
    reset, ``reset()`` before each episode and ``act(obs)`` every step."""

    requires_privileged_env = True
    obs_mode = "agent"
    is_placeholder = False

    def __init__(self, env_name: str, config: str | None = None):
        name = env_name.split(":")[-1]
        if name not in TASK_KINDS:
            raise ValueError(f"CabinetOracle handles {sorted(TASK_KINDS)}, not {env_name!r}")
        self.env_name = name
        self.kind = TASK_KINDS[name]
        self.config = OracleCabinetConfig.load(config or "oracle_cabinet")
        self.kin = RobotKinematics("single")
        t = self.config.tracking
        self.tracker = CoordinatedTracker(gain_vector(t.kp_base, t.kp_yaw, t.kp_height, t.kp_arm),
                                          gain_vector(t.ki_base, t.ki_yaw, t.ki_height, t.ki_arm),
                                          ControlConfig.load().action_ranges, t.speed_fraction, t.integral_share)
        self._nominal_q = self.kin.model.start_configuration(height=0.0)
        self._nominal_tcp = self.kin.tcp_pose(self._nominal_q, SIDE)  # start arm, base at the origin
        self.env = None
        self.reset()

    # ------------------------------------------------------------------ evaluator interface
    def bind_env(self, env) -> None:
        self.env = getattr(env, "unwrapped", env)
        self._episode_ready = False

    def reset(self) -> None:
        self.behavior_state = "idle"
        self.failure_reason: str | None = None
        self.events: list[str] = []  # every failure and retry of the episode, in order
        self.plan = _Plan()
        self._episode_ready = False

    def act(self, obs) -> np.ndarray:
        if self.env is None:
            raise RuntimeError("CabinetOracle needs bind_env(env.unwrapped) before act()")
        if not self._episode_ready:
            self._start_episode()
        q = self.env.robot_qpos()
        self.plan.phase_steps += 1
        return getattr(self, f"_step_{self.behavior_state}")(q)

    # ------------------------------------------------------------------ episode set-up
    def _start_episode(self) -> None:
        u, g = self.env, self.config.grasp
        spec = cabinet_spec(u.model_id)
        link = u.target_link.name
        self.grasps = handle_grasps(spec, link, g.finger_clearance_m, g.hook_clearance_m, g.tip_clearance_m)
        self.motion = LinkMotion(u.target_joint, only(u.target_link))
        self._tcp_entity = only(u.agent.robot.links_map[tcp_link(SIDE)])
        self.limits = np.asarray(u.target_limits, float)
        self.plan = _Plan()
        self._last_tcp = None
        self.tracker.reset()  # nothing of the last episode may carry over
        self.behavior_state = "approach"
        self._episode_ready = True

    def _fail(self, message: str) -> None:
        self.failure_reason = message
        self.events.append(message)

    def _set_phase(self, phase: str) -> None:
        self.behavior_state = phase
        self.plan.phase_steps = 0
        self.plan.ik_failures = 0
        self.tracker.reset()

    # ------------------------------------------------------------------ state
    def tcp_pose(self) -> np.ndarray:
        return pose_matrix(self._tcp_entity.entity_pose)

    def finger_opening(self) -> float:
        return float(np.mean(self.env.robot_qpos()[FINGERS[SIDE]]))

    def _finger_open(self) -> float:
        return self.plan.grasp.open_finger_m if self.plan.grasp else 0.04

    # ------------------------------------------------------------------ kinematics
    def _nominal_reference(self, T_tcp: np.ndarray, q_now: np.ndarray) -> np.ndarray:
        """Where the robot would stand with its start arm pose to put the TCP at ``T_tcp``:
        base turned so the start pose's approach axis matches, height to the target's."""
        a, a0 = T_tcp[:3, 2], self._nominal_tcp[:3, 2]
        yaw = math.atan2(a[1], a[0]) - math.atan2(a0[1], a0[0])
        yaw = q_now[BASE_YAW] + wrap_angle(yaw - q_now[BASE_YAW])  # the same turn, nearest the current yaw
        c, s = math.cos(yaw), math.sin(yaw)
        q = self._nominal_q.copy()
        q[BASE_XY] = T_tcp[:2, 3] - np.array([[c, -s], [s, c]]) @ self._nominal_tcp[:2, 3]
        q[BASE_YAW] = yaw
        q[HEIGHT] = float(np.clip(T_tcp[2, 3] - self._nominal_tcp[2, 3], *HEIGHT_RANGE_M))
        return q

    def _solve(self, q_ref: np.ndarray, T: np.ndarray, base: bool = True):
        """Whole-body IK for TCP pose ``T``; ``base=False`` keeps the base where it is."""
        target = GripperTarget(SIDE, T[:3, 3].copy(), T[:3, :3].copy(), self.config.ik.pos_tol_m,
                               self.config.ik.rot_tol_rad)
        return self.kin.solve_ik(q_ref, [target], movable=self.kin.joint_mask(base=base, yaw=base))

    def _solve_arm_first(self, q: np.ndarray, T: np.ndarray):
        """Short precise moves: the arm alone tracks far better than a base that still settles;
        the base joins in only if the arm cannot reach."""
        res = self._solve(q, T, base=False)
        return res if res.success else self._solve(q, T)

    def _travel_time(self, q_from: np.ndarray, q_to: np.ndarray) -> float:
        """Seconds a coordinated move takes at full speed (the slowest joint decides)."""
        d = np.abs(q_to - q_from)
        d[BASE_YAW] = abs(wrap_angle(q_to[BASE_YAW] - q_from[BASE_YAW]))
        v = self.tracker.vmax
        moving = ~np.isnan(v)
        return float(np.max(d[moving] / v[moving]))

    # ------------------------------------------------------------------ approach
    def _plan_approach(self, q: np.ndarray) -> bool:
        """Choose the grasp whose pre-grasp pose is quickest to reach; False (and a recorded
        failure) when IK finds none."""
        T_link = self.motion.link_pose()
        best, last_failure = None, None
        for grasp in self.grasps:
            T_grasp = T_link @ grasp.tcp_in_link
            T_pre = translated(T_grasp, -self.config.grasp.pregrasp_distance_m * T_grasp[:3, 2])
            for q_ref in (self._nominal_reference(T_pre, q), q):
                res = self._solve(q_ref, T_pre)
                if not res.success:
                    last_failure = res.failure
                    continue
                cost = self._travel_time(q, res.q)
                if best is None or cost < best[0]:
                    best = (cost, grasp, res.q, T_pre, T_grasp)
                break
        if best is None:
            self._fail(f"approach: IK found no pre-grasp pose ({last_failure})")
            return False
        _, grasp, q_goal, T_pre, T_grasp = best
        self.plan = _Plan(grasp=grasp, q_goal=q_goal, line_from=T_pre, line_to=T_grasp)
        return True

    def _step_approach(self, q: np.ndarray) -> np.ndarray:
        p = self.plan
        if p.q_goal is None or p.phase_steps > self.config.approach.max_approach_steps:
            if p.q_goal is not None:
                self._fail(f"approach: pre-grasp pose not reached in {p.phase_steps} steps; re-planning")
            if not self._plan_approach(q):
                return self.tracker.hold(self._finger_open())
            self.plan.phase_steps = 1
            p = self.plan
        T = self.tcp_pose()
        pos_err, rot_err = pose_errors(T, p.line_from)
        speed = np.linalg.norm(T[:3, 3] - self._last_tcp[:3, 3]) / C.STEP_DT if self._last_tcp is not None else np.inf
        self._last_tcp = T
        a = self.config.approach
        # Moving in while the base still coasts would swing the fingers sideways into the handle.
        if pos_err < a.arrive_pos_tol_m and rot_err < a.arrive_rot_tol_rad and speed < a.arrive_speed_m_s:
            self._start_insertion()
            return self._step_pregrasp(q)
        return self.tracker.action(q, p.q_goal, self._finger_open())

    def _restart_approach(self) -> None:
        self._set_phase("approach")
        self._last_tcp = None
        self.plan.q_goal = None  # plan afresh from where the robot and the link are now

    # ------------------------------------------------------------------ insertion
    def _start_line(self, phase: str, T_from: np.ndarray, T_to: np.ndarray) -> None:
        """A straight TCP move from ``T_from`` to ``T_to`` (orientation of ``T_to``), one IK
        waypoint per step (``_waypoint``)."""
        p = self.plan
        p.line_from, p.line_to = T_from, T_to
        self._set_phase(phase)
        dist = np.linalg.norm(T_to[:3, 3] - T_from[:3, 3])
        p.n_waypoints = max(1, int(math.ceil(dist / self.config.approach.insert_step_m)))
        p.waypoint = 0

    def _start_insertion(self) -> None:
        self._start_line("pregrasp", self.plan.line_from, self.plan.line_to)

    def _waypoint(self, k: int) -> np.ndarray:
        p = self.plan
        s = min(1.0, k / p.n_waypoints)
        T = p.line_to.copy()
        T[:3, 3] = (1 - s) * p.line_from[:3, 3] + s * p.line_to[:3, 3]
        return T

    def _step_pregrasp(self, q: np.ndarray) -> np.ndarray:
        p, a = self.plan, self.config.approach
        p.waypoint = min(p.waypoint + 1, p.n_waypoints)
        if p.waypoint == p.n_waypoints:
            pos_err, _ = pose_errors(self.tcp_pose(), p.line_to)
            if pos_err < a.settle_pos_tol_m or p.phase_steps - p.n_waypoints > a.max_settle_steps:
                p.last_opening = None
                self._set_phase("grasp")
                return self._step_grasp(q)
        res = self._solve_arm_first(q, self._waypoint(p.waypoint))
        if not res.success:
            p.ik_failures += 1
            self._fail(f"pregrasp: IK failed at waypoint {p.waypoint}/{p.n_waypoints} ({res.failure})")
            if p.ik_failures > self.config.pull.max_ik_failures:
                self._restart_approach()
            return self.tracker.hold(self._finger_open())
        p.q_goal = res.q
        return self.tracker.action(q, p.q_goal, self._finger_open())

    # ------------------------------------------------------------------ grasp
    def _step_grasp(self, q: np.ndarray) -> np.ndarray:
        p, g = self.plan, self.config.grasp
        opening = self.finger_opening()
        closing = p.last_opening is None or p.last_opening - opening > g.fingers_settled_m
        p.last_opening = opening
        if p.phase_steps <= g.close_steps or (closing and p.phase_steps <= g.max_close_steps):
            return self.tracker.action(q, p.q_goal, SQUEEZE)
        if p.grasp.style == "hook" and not self._hooked():
            self._fail(f"grasp: fingers closed on the handle, not behind it (opening {self.finger_opening():.4f} m)")
            self._set_phase("release")
            return self._step_release(q)
        p.tcp_in_link = np.linalg.inv(self.motion.link_pose()) @ self.tcp_pose()
        p.last_offset = None
        p.q_cmd = None
        self._set_phase("pull")
        return self._step_pull(q)

    def _hooked(self) -> bool:
        """Behind the handle the pads close past it; on it they stop at its half width."""
        g = self.plan.grasp
        return self.finger_opening() < g.part_half_width_m - self.config.grasp.hook_check_margin_m

    # ------------------------------------------------------------------ pull
    def _joint_goal(self) -> float:
        lo, hi = self.limits
        return lo + self.config.pull.goal_fraction * (hi - lo)

    def _speed(self) -> float:
        """Joint speed to pull at (m/s or rad/s): the held point moves at ``speed_m_s``. A pinch
        is slowed so that the joint's damping force stays within what friction between the pads
        holds, and capped in speed."""
        c = self.config.pull
        lever = self._lever()
        speed = c.speed_m_s / lever
        if self.plan.grasp.style != "pinch":
            return speed
        squeeze = 2 * C.FINGER_STIFFNESS * self.plan.grasp.part_half_width_m  # both drives, target 0
        force = c.pinch_friction_budget * squeeze
        pinch_speed = force * lever / max(self.env.target_joint.damping, 1e-6)
        pinch_speed = min(pinch_speed, c.pinch_max_speed_m_s / lever)  # fast moves add inertia and tracking forces
        return min(speed, pinch_speed)

    def _leash(self) -> float:
        """How far the commanded joint value may run ahead of where the TCP is."""
        return self.config.pull.leash_m / self._lever()

    def _lever(self) -> float:
        """Metres of motion of the held point per unit of joint motion."""
        return 1.0 if self.motion.joint_type == "prismatic" else self._lever_arm()

    def _lever_arm(self) -> float:
        """Distance of the held point from the hinge axis (m)."""
        G = pose_matrix(self.env.target_joint.get_global_pose())
        d = self.tcp_pose()[:3, 3] - G[:3, 3]
        axis = G[:3, 0]
        return float(np.linalg.norm(d - np.dot(d, axis) * axis))

    def _tcp_offset_along_motion(self) -> float:
        """Joint-value difference between where the TCP is and where the grasp point is: the
        displacement (drawer) or angle (door) that would carry the grasp point to the TCP."""
        G = pose_matrix(self.env.target_joint.get_global_pose())
        axis, anchor = G[:3, 0], G[:3, 3]
        held = (self.motion.link_pose() @ self.plan.tcp_in_link)[:3, 3]
        tcp = self.tcp_pose()[:3, 3]
        if self.motion.joint_type == "prismatic":
            return float(np.dot(tcp - held, axis))
        a, b = held - anchor, tcp - anchor
        a, b = a - np.dot(a, axis) * axis, b - np.dot(b, axis) * axis
        return float(math.atan2(np.dot(np.cross(a, b), axis), np.dot(a, b)))

    def _pull_target(self, q_joint: float, q_cmd: float) -> np.ndarray:
        """TCP pose for the joint at ``q_cmd``. A pinch turns only part of the way: turning the
        pads ahead of the plate they hold twists it and pries the fingers open."""
        p = self.plan
        T = self.motion.link_pose_at(q_joint, q_cmd) @ p.tcp_in_link
        if p.grasp.style == "pinch":
            f = self.config.pull.pinch_rotation_lead
            T[:3, :3] = (self.motion.link_pose_at(q_joint, q_joint + f * (q_cmd - q_joint)) @ p.tcp_in_link)[:3, :3]
        return T

    def _step_pull(self, q: np.ndarray) -> np.ndarray:
        p, c = self.plan, self.config.pull
        if self.env.open_fraction() >= c.done_fraction:
            self._set_phase("hold")
            return self._step_hold(q)
        slip, _ = pose_errors(self.tcp_pose(), self.motion.link_pose() @ p.tcp_in_link)
        if slip > c.slip_distance_m:
            self._fail(f"pull: lost the {p.grasp.style} grasp ({slip:.3f} m off) at open fraction "
                       f"{self.env.open_fraction():.2f}")
            self._set_phase("release")
            return self._step_release(q)
        q_joint = self.env.target_qpos()
        # Lead from where the TCP is along the motion, not from the joint: a grip that stretches
        # (a pinch sliding a few mm) would otherwise eat the lead and stall the motion.
        offset = max(0.0, self._tcp_offset_along_motion())
        if p.grasp.style == "pinch" and offset * self._lever() > c.pinch_regrip_slide_m:
            self.events.append(f"pull: pinch pads crept {offset * self._lever():.3f} m at open fraction "
                               f"{self.env.open_fraction():.2f}; regripping")
            self._set_phase("regrip")  # the pads crept towards the plate's edge: take a fresh hold
            return self._step_regrip(q)
        # The commanded joint value advances at the pull speed (ramped up: inertia loads the grip),
        # on a leash around where the TCP is; the leash counts from the TCP, not the joint: a grip
        # that stretches (a pinch sliding a few mm) would otherwise eat the lead and stall.
        q_tcp = q_joint + offset
        ramp = min(1.0, (p.phase_steps + 1) / c.ramp_steps)
        advance = self._speed() * ramp * self._sliding_brake(offset) * C.STEP_DT
        leash = self._leash()
        p.q_cmd = q_tcp if p.q_cmd is None else p.q_cmd
        p.q_cmd = min(float(np.clip(p.q_cmd + advance, q_tcp - leash, q_tcp + leash)), self._joint_goal() + offset)
        for q_cmd in (p.q_cmd, (p.q_cmd + q_tcp) / 2):
            res = self._solve(q, self._pull_target(q_joint, q_cmd))
            if res.success:
                p.ik_failures = 0
                p.q_goal = res.q
                return self.tracker.action(q, p.q_goal, SQUEEZE, integrate=True)
        p.ik_failures += 1
        self._fail(f"pull: IK failed at open fraction {self.env.open_fraction():.2f} ({res.failure})")
        if p.ik_failures > c.max_ik_failures:
            self._set_phase("release")
        return self.tracker.hold(SQUEEZE)

    def _sliding_brake(self, offset: float) -> float:
        """Speed factor of a pinch: slows down while the pads slide along the plate they hold,
        recovers while they hold fast. (Hooks cannot slide: always 1.)"""
        p, c = self.plan, self.config.pull
        if p.grasp.style != "pinch":
            return 1.0
        lever = self._lever()
        sliding = (offset - p.last_offset) * lever if p.last_offset is not None else 0.0
        p.last_offset = offset
        if sliding > c.pinch_slide_per_step_m:
            p.speed_factor = max(c.pinch_min_speed_factor, p.speed_factor * 0.8)
        else:
            p.speed_factor = min(1.0, p.speed_factor * 1.05)
        return p.speed_factor

    # ------------------------------------------------------------------ hold / release
    def _step_hold(self, q: np.ndarray) -> np.ndarray:
        if self.env.open_fraction() < self.config.pull.done_fraction - 0.02:
            self._set_phase("pull")  # something pushed it back
        return self.tracker.hold(SQUEEZE)

    def _step_regrip(self, q: np.ndarray) -> np.ndarray:
        """Open in place, move back to the planned hold on the plate, close again."""
        p = self.plan
        if p.phase_steps > self.config.pull.release_steps:
            self._start_line("pregrasp", self.tcp_pose(), self.motion.link_pose() @ p.grasp.tcp_in_link)
            return self._step_pregrasp(q)
        return self.tracker.hold(self._finger_open())

    def _step_release(self, q: np.ndarray) -> np.ndarray:
        """Open the fingers in place, so backing out does not drag the link along."""
        if self.plan.phase_steps > self.config.pull.release_steps:
            self._start_retreat()
            return self._step_retreat(q)
        return self.tracker.hold(self._finger_open())

    def _start_retreat(self) -> None:
        T = self.tcp_pose()
        self._start_line("retreat", T, translated(T, -self.config.grasp.pregrasp_distance_m * T[:3, 2]))

    def _step_retreat(self, q: np.ndarray) -> np.ndarray:
        p = self.plan
        p.waypoint += 1
        if p.waypoint > p.n_waypoints:
            self._restart_approach()
            return self._step_approach(q)
        res = self._solve_arm_first(q, self._waypoint(p.waypoint))
        if not res.success:
            self._fail(f"retreat: IK failed at waypoint {p.waypoint}/{p.n_waypoints} ({res.failure}); "
                       "approaching from here")
            self._restart_approach()
            return self.tracker.hold(self._finger_open())
        p.q_goal = res.q
        return self.tracker.action(q, p.q_goal, self._finger_open())
