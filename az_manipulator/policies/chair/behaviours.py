"""The PushChair policy's leaves: see the chair, go behind it, take up the hug posture, engage,
take hold, carry it to the target, back off, and the conditions between them.

Every motion publishes a joint target: the hands' posture comes from one dual-arm IK solve per
hand spacing (:class:`~az_manipulator.planning.postures.PostureSolver`, in the policy), and the
base is driven by velocity targets computed here from what is perceived, so each step is a
feedback step. State lives in attributes (one attempt's) and in the episode object
(:class:`~az_manipulator.policies.chair.episode.ChairEpisode`, what lasts).
"""
from __future__ import annotations

import numpy as np
from py_trees.common import Status

from az_manipulator.control.base_velocity import speed_towards, velocity_target, yaw_target
from az_manipulator.planar import heading, to_robot, wrap_angle, yaw_of
from az_manipulator.policies.chair.config import PushChairConfig
from az_manipulator.policies.dual_arm import (EPISODE_KEY, EpisodeBookkeeping, EpisodeCondition, JointTargetMotion,
                                             KeepTarget)
from az_manipulator.robot_geometry import BASE_XY, BASE_YAW, BOTH_ARMS, HEIGHT

TARGET_XY = np.zeros(2)  # the task's target in the world frame: the origin (a fact of the task, not perceived)
WAYPOINT_SLOW_GAIN_PER_S = 3.0  # going round the chair: speed = this x distance to the waypoint, near it


class _ChairFacts:
    """What every chair leaf asks of the episode's belief (world frame W, robot frame R)."""

    @property
    def chair(self):
        return self.episode.tracker

    def distance_to_target(self) -> float:
        return float(np.linalg.norm(self.chair.centre - TARGET_XY)) if self.chair.seen else float("inf")

    def chair_ahead(self) -> np.ndarray | None:
        """The chair centre ``p_R`` in the robot frame (x ahead, y left)."""
        return None if not self.chair.seen else to_robot(self.q, self.chair.centre)


class ChairMotion(_ChairFacts, JointTargetMotion):
    """A chair motion: the policy's config, and the hug posture added to its joint targets."""

    def __init__(self, name: str, board, robot, cfg: PushChairConfig, budget_steps: int):
        super().__init__(name, board, robot, budget_steps)
        self.cfg = cfg

    def with_posture(self, q_target: np.ndarray) -> np.ndarray:
        """The hug posture's arms and body height (arms as they are while no posture is chosen)."""
        if self.episode.hug_arms is not None:
            q_target[BOTH_ARMS] = self.episode.hug_arms
        q_target[HEIGHT] = self.cfg.hug.body_height_m
        return q_target

    def turn_towards_chair(self, q: np.ndarray, ahead_R: np.ndarray) -> float:
        """Yaw target facing the chair, at the free turn rate."""
        want = float(q[BASE_YAW] + np.arctan2(ahead_R[1], ahead_R[0]))
        return yaw_target(q, want, self.cfg.approach.free_turn_rate_rad_s, self.robot.kp_yaw())


# ---------------------------------------------------------------------- motions
class SeeChair(_ChairFacts, KeepTarget):
    """Keep still until the chair is perceived."""

    def done(self) -> bool:
        return self.chair.seen


class GoBehind(ChairMotion):
    """Circle the chair (arms still in their start pose, clear of it) to its far side from the
    target; skipped when the target is already nearly straight ahead, or the chair is near it."""

    def start(self) -> None:
        g = self.cfg.go_behind
        self.needed = bool(self.chair.seen and self.distance_to_target() >= g.min_distance_m
                           and self.target_off_line() > g.max_angle_rad)

    def target_off_line(self) -> float:
        """Angle between the line robot -> chair and the line chair -> target (0: pushed straight)."""
        p_W = self.chair.centre
        to_chair = p_W - self.q[BASE_XY]
        to_target = TARGET_XY - p_W
        return abs(wrap_angle(yaw_of(to_target) - yaw_of(to_chair)))

    def done(self) -> bool:
        return (not self.needed) or (self.chair.seen and self.target_off_line() <= self.cfg.go_behind.done_angle_rad)

    def command(self):
        g, q, p_W = self.cfg.go_behind, self.q, self.chair.centre
        rel = q[BASE_XY] - p_W  # chair -> robot
        radius = max(float(np.linalg.norm(rel)), g.radius_min_m)
        bearing = yaw_of(rel)
        behind = float(np.arctan2(p_W[1] - TARGET_XY[1], p_W[0] - TARGET_XY[0]))  # target -> chair, extended
        waypoint_bearing = bearing + float(np.clip(wrap_angle(behind - bearing), -g.step_rad, g.step_rad))
        waypoint_W = p_W + radius * heading(waypoint_bearing)
        rest = waypoint_W - q[BASE_XY]
        dist = float(np.linalg.norm(rest))
        t = self.robot.held_target()
        speed = min(g.speed_m_s, WAYPOINT_SLOW_GAIN_PER_S * dist)
        t[BASE_XY] = velocity_target(q, rest / max(dist, 1e-9) * speed, self.robot.kp_xy())
        face = float(np.arctan2(-rel[1], -rel[0]))
        t[BASE_YAW] = yaw_target(q, face, self.cfg.approach.free_turn_rate_rad_s, self.robot.kp_yaw())
        return self.joint_command(t)


class HugPosture(ChairMotion):
    """Face the chair and bring both hands down beside it, the body at hugging height. The
    narrowest hand spacing whose sweep is clear of the chair is chosen (and kept for this hug);
    while none is clear, the base turns to face the chair and, if it is close, backs away."""

    READS = ("chair_half_width_m", "chair_nearest_m")
    WRITES = (EPISODE_KEY,)  # the chosen posture goes into the episode object

    def start(self) -> None:
        self.episode.hug_arms = None

    def _choose(self) -> None:
        ep = self.episode
        if ep.hug_arms is not None:
            return
        reach = self.read("chair_half_width_m", 0.0)
        for lateral in sorted(self.robot.hug_postures):
            if lateral - self.cfg.approach.sweep_margin_m > reach:
                ep.hug_arms = self.robot.hug_postures[lateral]
                ep.hug_lateral_m = lateral
                return

    def command(self):
        a, q, ahead = self.cfg.approach, self.q, self.chair_ahead()
        self._choose()  # while commanding: a posture chosen this tick is not "reached" this tick
        t = self.robot.held_target()
        if ahead is not None:
            t[BASE_YAW] = self.turn_towards_chair(q, ahead)
        t[BASE_XY] = q[BASE_XY]
        if self.episode.hug_arms is None:  # arms keep their joints until a way is clear
            if self.read("chair_nearest_m", np.inf) < a.sweep_clearance_m:
                t[BASE_XY] = velocity_target(q, -heading(q[BASE_YAW]) * a.back_off_speed_m_s, self.robot.kp_xy())
            return self.joint_command(t)
        return self.joint_command(self.with_posture(t))

    def done(self) -> bool:
        a, h, q, ahead, arms = self.cfg.approach, self.cfg.hug, self.q, self.chair_ahead(), self.episode.hug_arms
        if arms is None or ahead is None:
            return False
        facing = abs(float(np.arctan2(ahead[1], ahead[0]))) <= a.face_tol_rad
        reached = np.max(np.abs(q[BOTH_ARMS] - arms)[self.robot.arm_joint_mask]) <= h.reached_rad
        return facing and reached and abs(q[HEIGHT] - h.body_height_m) <= h.height_tol_m

    def failure(self) -> str | None:
        return None if self.robot.hug_postures else "no IK solution for any hug posture"


class Engage(ChairMotion):
    """Drive forward, facing the chair, until its back meets the body column: then the chair
    is between the arms and moves with the robot. Met: its rear (or its seat-view centre) is
    as close as the body, or the base keeps advancing while the chair keeps its place ahead."""

    READS = ("chair_rear_ahead_m", "seat_ahead_m")

    def start(self) -> None:
        self.history: list = []  # (base xy in W, chair centre's robot-frame x) per tick

    def _met(self) -> bool:
        a = self.cfg.approach
        rear = self.read("chair_rear_ahead_m", np.nan)
        seat = self.read("seat_ahead_m", np.nan)  # the seat seen from above: hugged
        return bool((np.isfinite(rear) and rear <= a.engaged_rear_m) or
                    (np.isfinite(seat) and seat <= a.engaged_centre_m))

    def observe(self) -> None:
        if self._met():
            return  # done this tick: nothing more to record
        ahead = self.chair_ahead()
        self.history.append((self.q[BASE_XY].copy(), np.nan if ahead is None else float(ahead[0])))

    def done(self) -> bool:
        a = self.cfg.approach
        if self._met():
            return True
        if len(self.history) <= a.contact_steps:
            return False
        rear = self.read("chair_rear_ahead_m", np.nan)
        (xy0, x0), (xy1, x1) = self.history[-a.contact_steps - 1], self.history[-1]
        advanced = float(np.linalg.norm(xy1 - xy0)) >= a.contact_advance_m
        within_reach = not np.isfinite(rear) or rear <= a.contact_max_rear_m
        kept_place = np.isfinite(x0) and np.isfinite(x1) and abs(x1 - x0) <= a.contact_still_m
        return bool(advanced and within_reach and kept_place)

    def command(self):
        a, q, ahead = self.cfg.approach, self.q, self.chair_ahead()
        if ahead is None or self.episode.hug_arms is None:
            return None
        t = self.with_posture(self.robot.held_target())
        t[BASE_YAW] = self.turn_towards_chair(q, ahead)
        rear = self.read("chair_rear_ahead_m", np.nan)
        gap = (rear - a.engaged_rear_m) if np.isfinite(rear) else (ahead[0] - a.engaged_centre_m)
        speed = speed_towards(max(gap, 0.0), a.engage_speed_m_s, a.engage_slow_gain_per_s, a.engage_min_speed_m_s)
        t[BASE_XY] = velocity_target(q, heading(q[BASE_YAW]) * speed, self.robot.kp_xy())
        return self.joint_command(t)


class Carry(ChairMotion):
    """``carry.method: keep_heading`` (the seed's): drive the hugged chair's centre, re-estimated
    every step, to the target; the base keeps its heading."""

    def done(self) -> bool:
        return self.distance_to_target() <= self.cfg.carry.stop_m

    def command(self):
        q, ahead = self.q, self.chair_ahead()
        if ahead is None:
            return None
        t = self.with_posture(self.robot.held_target())
        to_go = TARGET_XY - self.chair.centre
        dist = float(np.linalg.norm(to_go))
        t[BASE_XY] = velocity_target(q, self.velocity(q, ahead, to_go, dist), self.robot.kp_xy())
        t[BASE_YAW] = self.yaw(q, to_go, dist)
        return self.joint_command(t)

    def velocity(self, q: np.ndarray, ahead_R: np.ndarray, to_go_W: np.ndarray, dist: float) -> np.ndarray:
        c = self.cfg.carry
        return to_go_W / max(dist, 1e-9) * speed_towards(dist, c.speed_m_s, c.slow_gain_per_s, c.min_speed_m_s)

    def yaw(self, q: np.ndarray, to_go_W: np.ndarray, dist: float) -> float:
        return q[BASE_YAW]


class TurnAndWatchCarry(Carry):
    """``carry.method: turn_and_watch``: turn so the chair goes ahead of the base (pushed by the
    body, not dragged sideways by one hand), slow down while the target lies off the heading, keep
    the chair at its engaged distance; stop when the seat tilts or the chair is lost."""

    def start(self) -> None:
        self.tilted_steps = 0

    def observe(self) -> None:
        tilt = self.chair.tilt_rad
        self.tilted_steps = self.tilted_steps + 1 if np.isfinite(tilt) and tilt > self.cfg.carry.max_tilt_rad else 0

    def velocity(self, q, ahead_R, to_go_W, dist):
        c = self.cfg.carry
        speed = speed_towards(dist, c.speed_m_s, c.slow_gain_per_s, c.min_speed_m_s)
        along = float(to_go_W @ heading(q[BASE_YAW])) / max(dist, 1e-9)
        speed *= max(c.min_speed_share, along)
        v_W = to_go_W / max(dist, 1e-9) * speed
        keep = self.episode.engaged_ahead_m
        if keep is not None:  # the chair drifting ahead of the body: catch up, keep it hugged
            v_W = v_W + heading(q[BASE_YAW]) * c.keep_contact_gain * max(0.0, float(ahead_R[0]) - keep)
        return v_W

    def yaw(self, q, to_go_W, dist):
        c = self.cfg.carry
        if dist > c.turn_min_dist_m:
            return yaw_target(q, yaw_of(to_go_W), c.turn_rate_rad_s, self.robot.kp_yaw())
        return q[BASE_YAW]

    def failure(self) -> str | None:
        c, a, ahead = self.cfg.carry, self.cfg.approach, self.chair_ahead()
        if self.tilted_steps >= c.tilt_steps:
            return f"chair tilting ({np.degrees(self.chair.tilt_rad):.0f} deg)"
        if ahead is not None and ahead[0] > a.lost_m:
            return "chair left behind"
        if ahead is not None and abs(ahead[1]) > a.lost_sideways_m:
            return "chair slipped out sideways"
        if "seat" in self.cfg.belief.sources and self.chair.steps_without_seat >= a.lost_unseen_steps:
            return f"seat out of view for {self.chair.steps_without_seat} steps: chair lost"
        return None


class BackOff(ChairMotion):
    """Let go: back straight out of the hug (the hands slide back along the chair's sides) and
    wait for the chair to come to rest; then the hands are off (in the episode)."""

    WRITES = (EPISODE_KEY,)

    def start(self) -> None:
        self.chair.let_go()
        q = self.q
        self.goal_W = q[BASE_XY] - heading(q[BASE_YAW]) * self.cfg.settle.back_off_m
        self.keep_yaw = float(q[BASE_YAW])

    def command(self):
        s, q = self.cfg.settle, self.q
        t = self.with_posture(self.robot.held_target())
        rest = self.goal_W - q[BASE_XY]
        dist = float(np.linalg.norm(rest))
        v_W = rest / max(dist, 1e-9) * speed_towards(dist, s.back_off_speed_m_s, s.back_off_slow_gain_per_s)
        t[BASE_XY] = velocity_target(q, v_W, self.robot.kp_xy())
        t[BASE_YAW] = self.keep_yaw
        return self.joint_command(t)

    def done(self) -> bool:
        s = self.cfg.settle
        backed = float(np.linalg.norm(self.goal_W - self.q[BASE_XY])) <= s.backed_off_m
        return bool(backed and self.chair.still(s.still_m))

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.SUCCESS:
            self.episode.hands_off = True


# ---------------------------------------------------------------------- bookkeeping
class HandsOn(EpisodeBookkeeping):
    def apply(self) -> None:
        self.episode.hands_off = False


class HoldChair(_ChairFacts, EpisodeBookkeeping):
    """From here on the chair moves with the robot; remember how far ahead it sits."""

    def apply(self) -> None:
        self.chair.hold(self.q)
        ahead = self.chair_ahead()
        self.episode.engaged_ahead_m = float(ahead[0]) if ahead is not None else None


# ---------------------------------------------------------------------- conditions
class HoldingChair(_ChairFacts, EpisodeCondition):
    def holds(self) -> bool:
        return self.chair.held


class ChairPlaced(_ChairFacts, EpisodeCondition):
    """``settle.finish: keep_hugging``: the chair rests within tolerance of the target."""

    def __init__(self, name: str, board, cfg: PushChairConfig):
        super().__init__(name, board)
        self.settle = cfg.settle

    def holds(self) -> bool:
        s = self.settle
        return self.chair.seen and self.distance_to_target() <= s.tolerance_m and self.chair.still(s.still_m)


class ChairPlacedAndFree(ChairPlaced):
    """``settle.finish: let_go``: placed, and the robot has let go of it."""

    def holds(self) -> bool:
        return self.chair.seen and self.episode.hands_off and super().holds()
