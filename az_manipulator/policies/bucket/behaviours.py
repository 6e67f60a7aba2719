"""The MoveBucket policy's leaves: plan a hug or a rim grasp (dual-arm IK), reach, squeeze or
close, lift, carry over the platform, set down, let go, back off, and the conditions between.

A plan is solved once when its leaf starts (whole-body IK for the pre-pose, then arm-only IK for
the holding pose from there), so the hands reach their pre-pose with the base already where the
hold needs it. From then on every leaf publishes joint targets: the height actuator lifts and
lowers the bucket, the base carries it under velocity targets from the tracked bucket. State
lives in attributes (one attempt's) and in the episode object
(:class:`~az_manipulator.policies.bucket.episode.BucketEpisode`: the belief and the plan).
"""
from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from py_trees.common import Status

from az_manipulator.control.base_velocity import speed_towards, velocity_target
from az_manipulator.planar import heading, wrap_angle
from az_manipulator.planning.ik import GripperTarget
from az_manipulator.planning.postures import tcp_rotation
from az_manipulator.policies.bucket.config import MoveBucketConfig
from az_manipulator.policies.bucket.episode import HoldPlan
from az_manipulator.policies.dual_arm import (EPISODE_KEY, CountAttempt, DualArmRobot, EpisodeCondition,
                                             JointTargetMotion, KeepTarget)
from az_manipulator.robot_geometry import BASE_XY, BASE_YAW, BOTH_ARMS, HEIGHT, HEIGHT_RANGE_M

TARGET_XY = np.zeros(2)  # the task's target in the world frame: the platform, centred on the origin (a task fact)
PLATFORM_TOP_Z = 0.1  # the platform's top face (a task fact: a 0.2 m tall box on the floor)


def _targets(centre_W, rim_dir_right, radius, z, R_right, R_left, pos_tol, rot_tol):
    """Right and left TCP targets on opposite sides of ``centre_W`` along ``rim_dir_right``."""
    d = np.array([rim_dir_right[0], rim_dir_right[1], 0.0])
    c = np.array([centre_W[0], centre_W[1], z])
    return [GripperTarget("right", c + d * radius, R_right, pos_tol, rot_tol),
            GripperTarget("left", c - d * radius, R_left, pos_tol, rot_tol)]


class BucketRobot(DualArmRobot, Protocol):
    """The bucket policy as its leaves see it: a dual-arm robot that also says the height a held
    bucket's rim is predicted from (``belief.held_reference``; None: the height actuator's)."""

    def lift_reference_z(self, q: np.ndarray) -> float | None: ...


class _BucketFacts:
    @property
    def bucket(self):
        return self.episode.tracker

    @property
    def plan(self) -> HoldPlan:
        return self.episode.plan


class BucketMotion(_BucketFacts, JointTargetMotion):
    """A bucket motion: the policy's config and the reach checks."""

    def __init__(self, name: str, board, robot, cfg: MoveBucketConfig, budget_steps: int):
        super().__init__(name, board, robot, budget_steps)
        self.cfg = cfg

    def base_reached(self, q_goal: np.ndarray) -> bool:
        q, r = self.q, self.cfg.reach
        return bool(np.linalg.norm(q[BASE_XY] - q_goal[BASE_XY]) <= r.base_m
                    and abs(wrap_angle(q[BASE_YAW] - q_goal[BASE_YAW])) <= r.yaw_rad
                    and abs(q[HEIGHT] - q_goal[HEIGHT]) <= r.height_m)

    def slipped(self) -> str | None:
        lift = self.cfg.lift
        if self.bucket.dropped_by(lift.slip_m, lift.slip_top_m):
            return f"bucket slipped ({self.bucket.drop_m * 100:.0f} cm below the hands)"
        return None


# ---------------------------------------------------------------------- planning
class PlanHold(BucketMotion):
    """Plans the attempt's hold when it starts (one tick): SUCCESS with a plan, FAILURE with why."""

    WRITES = (EPISODE_KEY, "ik_result")

    def __init__(self, name: str, board, robot, cfg: MoveBucketConfig):
        super().__init__(name, board, robot, cfg, 1)

    def start(self) -> None:
        self.episode.plan = HoldPlan()
        self.why = None if self.bucket.seen else "bucket not seen"
        if self.why is None:
            self.why = self.solve()

    def solve(self) -> str | None:
        """Fill the episode's plan; None, or why it cannot."""
        raise NotImplementedError

    def done(self) -> bool:
        return self.plan.hold is not None

    def failure(self) -> str | None:
        return self.why

    def command(self):
        return self.joint_command(self.robot.held_target())

    def nominal_seed(self, base_xy, yaw: float, height: float) -> np.ndarray:
        """The start arm pose on a base placed where the plan wants it: a solve from the far start
        pose can end in a local minimum."""
        seed = self.robot.kinematics.model.start_configuration(height)
        seed[BASE_XY], seed[BASE_YAW] = base_xy, yaw
        return seed


class PlanHug(PlanHold):
    """Pre-hug (hands outside the bucket's two sides, level with the hug) and hug (pressed on the
    wall under the lip) joint targets; the robot faces the bucket from where it stands."""

    def solve(self) -> str | None:
        h, kin, v, q = self.cfg.hug, self.robot.kinematics, self.bucket.view, self.q
        to_bucket = v.centre_xy - q[BASE_XY]
        face = math.atan2(to_bucket[1], to_bucket[0])
        right = -np.array([-math.sin(face), math.cos(face)])  # the robot's right, seen from the bucket
        z = self.hug_height(v)
        fwd = [math.cos(face), math.sin(face), 0.0]
        R_r, R_l = tcp_rotation([-right[0], -right[1], 0.0], fwd), tcp_rotation([right[0], right[1], 0.0], fwd)
        base_W = v.centre_xy - heading(face) * h.hold_distance_m
        outside = v.outer_radius_m + h.pre_clearance_m
        pre = kin.solve_ik(self.nominal_seed(base_W, face, self.cfg.reach.seed_height_m),
                           _targets(v.centre_xy, right, outside, z, R_r, R_l, h.pos_tol_m, h.rot_tol_rad))
        self.keys.set("ik_result", pre, overwrite=True)
        if not pre.success:
            return f"pre-hug IK: {pre.failure}"
        wall = v.inner_radius_m + h.wall_thickness_m - h.squeeze_m
        hold = kin.solve_ik(pre.q, _targets(v.centre_xy, right, wall, z, R_r, R_l, h.pos_tol_m, h.rot_tol_rad),
                            movable=kin.joint_mask(base=False, yaw=False, height=False))
        self.keys.set("ik_result", hold, overwrite=True)
        if not hold.success:
            return f"hug IK: {hold.failure}"
        self.episode.plan = HoldPlan("hug", pre.q, hold.q, "close", pre.q[BOTH_ARMS].copy())
        return None

    def hug_height(self, v) -> float:
        """TCP height of a hug: under the lip of a thick rim, just under the rim top of a thin one."""
        h = self.cfg.hug
        if v.graspable:  # thin rim: its lip is a few millimetres; the wall goes right up to it
            return float(v.rim_z - h.below_lip_m)
        lip = v.lip_bottom_m if np.isfinite(v.lip_bottom_m) else v.rim_z - h.lip_default_m
        return float(lip - h.below_lip_m)


class PlanGrasp(PlanHold):
    """Both grippers pointing down onto the rim at opposite points, fingers open across it,
    closing radially. The pair is the one with the least handle clutter, weighed against how far
    the base must turn to have the pair at its sides."""

    def solve(self) -> str | None:
        g, v, q = self.cfg.grasp, self.bucket.view, self.q
        theta = self.grasp_direction(v, q)
        right = np.array([math.cos(theta), math.sin(theta)])
        yaw = wrap_angle(theta + math.pi / 2)  # the right-hand grasp on the robot's right
        r = (v.inner_radius_m + v.outer_radius_m) / 2 + g.radial_offset_m
        R_r = tcp_rotation([0.0, 0.0, -1.0], [-right[0], -right[1], 0.0])
        R_l = tcp_rotation([0.0, 0.0, -1.0], [right[0], right[1], 0.0])
        base_W = v.centre_xy - heading(yaw) * g.hold_distance_m
        hold = self.robot.kinematics.solve_ik(
            self.nominal_seed(base_W, yaw, self.cfg.reach.seed_height_m),
            _targets(v.centre_xy, right, r, v.rim_z - g.depth_m, R_r, R_l, g.pos_tol_m, g.rot_tol_rad))
        self.keys.set("ik_result", hold, overwrite=True)
        if not hold.success:
            return f"grasp IK: {hold.failure}"
        # The pre-grasp is the grasp posture with the body raised: the fingers come down
        # straight onto the rim by the height actuator alone (an arm-only descent from a
        # separate pre-grasp solve ran out of reach for deeper grasps).
        pre = hold.q.copy()
        pre[HEIGHT] = min(pre[HEIGHT] + g.pre_height_m, HEIGHT_RANGE_M[1])
        self.episode.plan = HoldPlan("grasp", pre, hold.q, "open", None)
        return None

    def grasp_direction(self, v, q) -> float:
        """World direction (from the centre) of the right-hand grasp."""
        g = self.cfg.grasp
        robot_right = q[BASE_YAW] - math.pi / 2
        if v.sector_angles is None:
            return float(robot_right)
        n = len(v.sector_angles)
        clutter = v.handle_clutter + np.roll(v.handle_clutter, -n // 2)  # a sector and its opposite
        turn = np.abs([wrap_angle(a - robot_right) for a in v.sector_angles])
        cost = g.clutter_per_point * clutter + g.turn_per_rad * turn
        return float(v.sector_angles[int(np.argmin(cost))])


# ---------------------------------------------------------------------- reaching and holding
class ReachPrePose(BucketMotion):
    def done(self) -> bool:
        return self.base_reached(self.plan.pre) and self.arms_reached(self.plan.pre, self.cfg.reach.arm_rad)

    def command(self):
        return self.joint_command(self.plan.pre)


class TakeHold(BucketMotion):
    """Holds the planned pose until the hold is taken; then the bucket moves with the robot."""

    WRITES = (EPISODE_KEY,)

    def command(self):
        return self.joint_command(self.plan.hold)

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.SUCCESS:
            self.bucket.hold(self.q, self.robot.lift_reference_z(self.q))
            self.plan.lift_from = float(self.q[HEIGHT])


class Squeeze(TakeHold):
    """Hug: press the hands onto the wall for ``hug.squeeze_steps`` steps."""

    def done(self) -> bool:
        return self.steps >= self.cfg.hug.squeeze_steps


class CloseOnRim(TakeHold):
    """Grasp: lower the open fingers round the rim (by the height actuator), then close them for
    ``grasp.close_steps`` steps."""

    def start(self) -> None:
        self.closing_from: int | None = None  # the step the fingers were told to close

    def command(self):
        r, step = self.cfg.reach, self.steps + 1
        down = abs(self.q[HEIGHT] - self.plan.hold[HEIGHT]) <= r.height_m
        if down and self.arms_reached(self.plan.hold, r.close_at_rad):
            self.plan.fingers = "close"
            if self.closing_from is None:
                self.closing_from = step
        return super().command()

    def done(self) -> bool:
        return self.closing_from is not None and self.steps - self.closing_from >= self.cfg.grasp.close_steps


class Lift(BucketMotion):
    def goal(self) -> np.ndarray:
        t = self.plan.hold.copy()
        t[HEIGHT] = float(np.clip(self.plan.lift_from + self.cfg.lift.height_m, *HEIGHT_RANGE_M))
        return t

    def done(self) -> bool:
        return abs(self.q[HEIGHT] - self.goal()[HEIGHT]) <= self.cfg.lift.reached_m

    def failure(self) -> str | None:
        return self.slipped()

    def command(self):
        return self.joint_command(self.goal())


class Carry(BucketMotion):
    """Drive the held bucket's centre over the target, re-estimated every step."""

    def done(self) -> bool:
        return self.bucket.seen and float(np.linalg.norm(TARGET_XY - self.bucket.centre)) <= self.cfg.carry.stop_m

    def failure(self) -> str | None:
        return self.slipped()

    def command(self):
        c, q = self.cfg.carry, self.q
        t = self.plan.hold.copy()
        t[HEIGHT] = self.robot.held_target()[HEIGHT]
        to_go = TARGET_XY - self.bucket.centre
        dist = float(np.linalg.norm(to_go))
        v_W = to_go / max(dist, 1e-9) * speed_towards(dist, c.speed_m_s, c.slow_gain_per_s, c.min_speed_m_s)
        t[BASE_XY] = velocity_target(q, v_W, self.robot.kp_xy())
        t[BASE_YAW] = self.plan.hold[BASE_YAW]
        return self.joint_command(t)


class SetDown(BucketMotion):
    """Lower the body until the bucket's bottom is just above the platform's top, then wait a
    few steps for it to settle."""

    def start(self) -> None:
        s, q = self.cfg.set_down, self.robot.held_target()
        bottom = self.bucket.rim_z - self.episode.standing_height_m
        t = q.copy()
        too_high = bottom - PLATFORM_TOP_Z - s.clearance_m
        t[HEIGHT] = float(np.clip(q[HEIGHT] - too_high, *HEIGHT_RANGE_M))
        self.goal, self.settled = t, 0

    def _down(self) -> bool:
        return abs(self.q[HEIGHT] - self.goal[HEIGHT]) <= self.cfg.set_down.reached_m

    def observe(self) -> None:
        if self._down():
            self.settled += 1  # ticks at the bottom

    def done(self) -> bool:
        return self._down() and self.settled > self.cfg.set_down.settle_steps

    def command(self):
        return self.joint_command(self.goal)


class LetGo(BucketMotion):
    """Hug: move the hands back out to the pre-hug spacing. Grasp: open the fingers, then raise
    the hands above the rim. The bucket stays where it was put. (Which of the two follows the
    attempt's plan, made at run time; after a failed plan only the fingers are set.)"""

    WRITES = (EPISODE_KEY, "ik_result")

    def start(self) -> None:
        self.note = None  # why a straight retreat gave way to the pre-hug joints (kept in the feedback)
        self.bucket.let_go()
        t = self.robot.held_target()
        if self.plan.kind == "hug":
            arms = self.straight_out() if self.cfg.release.hug_retreat == "straight" else None
            arms = self.plan.release_arms if arms is None else arms
            if arms is not None:
                t[BOTH_ARMS] = arms
        self.plan.fingers = "open" if self.plan.kind == "grasp" else "close"
        self.goal = t

    def update(self) -> Status:
        status = super().update()
        if self.note:
            self.feedback_message = f"{self.feedback_message}; {self.note}"
        return status

    def straight_out(self) -> np.ndarray | None:
        """Both arms' joints (``BOTH_ARMS``) with each hand moved straight out from the bucket's
        wall (horizontally, its orientation kept) by the squeeze and ``release.retreat_clear_m``,
        the arms alone; None where the bucket is not seen or the arms cannot (the pre-hug joints
        then, said in the feedback)."""
        v, q, kin = self.bucket.view, self.q, self.robot.kinematics
        if v is None:
            self.note = "straight retreat: bucket not seen; to the pre-hug joints"
            return None
        out_m = self.cfg.hug.squeeze_m + self.cfg.release.retreat_clear_m
        targets = []
        for side in ("right", "left"):
            X = kin.tcp_pose(q, side)
            away = X[:2, 3] - v.centre_xy
            p = X[:3, 3].copy()
            p[:2] += away / max(float(np.linalg.norm(away)), 1e-9) * out_m
            targets.append(GripperTarget(side, p, X[:3, :3], self.cfg.hug.pos_tol_m, self.cfg.hug.rot_tol_rad))
        result = kin.solve_ik(q, targets, movable=kin.joint_mask(base=False, yaw=False, height=False))
        self.keys.set("ik_result", result, overwrite=True)
        if not result.success:
            self.note = f"straight retreat IK: {result.failure}; to the pre-hug joints"
            return None
        return result.q[BOTH_ARMS]

    def raised_height(self) -> float:
        return min(self.goal[HEIGHT] + self.cfg.release.raise_m, HEIGHT_RANGE_M[1])

    def command(self):
        t = self.goal.copy()
        if self.plan.kind == "grasp" and self.steps + 1 > self.cfg.release.open_steps:
            t[HEIGHT] = self.raised_height()
        return self.joint_command(t)

    def done(self) -> bool:
        r = self.cfg.release
        if self.steps < r.open_steps:
            return False
        if self.plan.kind == "grasp":
            return abs(self.q[HEIGHT] - self.raised_height()) <= self.cfg.reach.height_m
        return self.arms_reached(self.goal, r.open_arm_rad)


class BackOff(BucketMotion):
    """Back straight away from the bucket; then the hands are off (in the episode)."""

    WRITES = (EPISODE_KEY,)

    def start(self) -> None:
        q = self.q
        self.goal_W = q[BASE_XY] - heading(q[BASE_YAW]) * self.cfg.release.back_off_m
        self.t = self.robot.held_target()

    def command(self):
        r, q = self.cfg.release, self.q
        t = self.t.copy()
        rest = self.goal_W - q[BASE_XY]
        dist = float(np.linalg.norm(rest))
        speed = speed_towards(dist, r.back_off_speed_m_s, r.back_off_slow_gain_per_s)
        t[BASE_XY] = velocity_target(q, rest / max(dist, 1e-9) * speed, self.robot.kp_xy())
        return self.joint_command(t)

    def done(self) -> bool:
        return float(np.linalg.norm(self.goal_W - self.q[BASE_XY])) <= self.cfg.release.reached_m

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.SUCCESS:
            self.episode.hands_off = True


class SeeBucket(_BucketFacts, KeepTarget):
    """Keep still until the rim is perceived."""

    def done(self) -> bool:
        return self.bucket.seen


# ---------------------------------------------------------------------- conditions and bookkeeping
class BucketDelivered(_BucketFacts, EpisodeCondition):
    """On the platform, upright, within tolerance of the target, hands off."""

    def __init__(self, name: str, board, cfg: MoveBucketConfig):
        super().__init__(name, board)
        self.done_cfg = cfg.done

    def holds(self) -> bool:
        d, ep = self.done_cfg, self.episode
        if not self.bucket.seen or self.bucket.held or not ep.hands_off:
            return False
        standing = ep.standing_height_m
        on_platform = standing is not None and \
            abs(self.bucket.rim_z - (PLATFORM_TOP_Z + standing)) <= d.on_platform_tol_m
        upright = d.upright_views == 0 or self.bucket.upright_seen(d.upright_views)
        return bool(on_platform and upright and np.linalg.norm(self.bucket.centre - TARGET_XY) <= d.tolerance_m)


class ThinRim(_BucketFacts, EpisodeCondition):
    """The perception's majority verdict: the rim is thin enough to grasp."""

    def holds(self) -> bool:
        return self.bucket.graspable()


class ThickRim(ThinRim):
    def holds(self) -> bool:
        return not super().holds()


class CountAttemptHandsOn(CountAttempt):
    """Count the attempt; the hands are on the bucket again."""

    def apply(self) -> None:
        super().apply()
        self.episode.hands_off = False
