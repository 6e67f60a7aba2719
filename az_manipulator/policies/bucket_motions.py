"""The MoveBucket policy's motions as tree leaves: plan a hug or a rim grasp (dual-arm IK), reach,
squeeze or close, lift, carry over the platform, set down, let go, back off, hold still.

A plan is solved once when its leaf starts (whole-body IK for the pre-pose, then arm-only IK
for the holding pose from there), so the hands reach their pre-pose with the base already where
the hold needs it. From then on every leaf publishes joint targets: the height actuator lifts
and lowers the bucket, the base carries it under velocity targets from the tracked bucket.
"""
from __future__ import annotations

import math

import numpy as np

from az_manipulator.planning.ik import GripperTarget
from az_manipulator.behavior.leaves import GuardedAction
from az_manipulator.policies.dual_arm import DualArmMotions
from az_manipulator.policies.chair_bucket_motion import (ARM_SLICE, HEIGHT_JOINT, heading, speed_towards, tcp_rotation,
                                                         velocity_target, wrap_angle)

TARGET_XY = np.zeros(2)  # the task's target: the platform, centred on the origin (a task fact)
PLATFORM_TOP_Z = 0.1  # the platform's top face (a task fact: a 0.2 m tall box on the floor)
HEIGHT_LIMITS = (0.0, 1.6)  # the height actuator's range


def _targets(centre, rim_dir_right, radius, z, R_right, R_left, pos_tol, rot_tol):
    """Right and left TCP targets on opposite sides of ``centre`` along ``rim_dir_right``."""
    d = np.array([rim_dir_right[0], rim_dir_right[1], 0.0])
    c = np.array([centre[0], centre[1], z])
    return [GripperTarget("right", c + d * radius, R_right, pos_tol, rot_tol),
            GripperTarget("left", c - d * radius, R_left, pos_tol, rot_tol)]


class BucketMotions(DualArmMotions):
    """Leaf builders bound to one policy (its board, tracker, kinematics and config)."""

    @property
    def bucket(self):
        return self.p.tracker  # looked up per call: reset() makes a new tracker

    @property
    def plan(self) -> dict:
        return self.p.plan  # the current attempt's poses (reset per attempt)

    def fingers(self) -> dict:
        state = self.plan.get("fingers", "close")
        return {"right": state, "left": state}

    def arms_reached(self, q_goal: np.ndarray, tol: float) -> bool:
        err = np.abs(self.q()[ARM_SLICE] - q_goal[ARM_SLICE])[self.p.arm_joint_mask]
        return bool(np.max(err) <= tol)

    def base_reached(self, q_goal: np.ndarray) -> bool:
        q, r = self.q(), self.cfg.reach
        return bool(np.linalg.norm(q[0:2] - q_goal[0:2]) <= r.base_m and abs(wrap_angle(q[2] - q_goal[2])) <= r.yaw_rad
                    and abs(q[HEIGHT_JOINT] - q_goal[HEIGHT_JOINT]) <= r.height_m)

    def nominal_seed(self, base_xy, yaw: float, height: float) -> np.ndarray:
        """The start arm pose on a base placed where the plan wants it: a solve from the far start
        pose can end in a local minimum."""
        seed = self.p.kinematics.model.start_configuration(height)
        seed[0:2], seed[2] = base_xy, yaw
        return seed

    # ------------------------------------------------------------------ planning
    def plan_hug(self, name: str = "PlanHug") -> GuardedAction:
        """Pre-hug (hands outside the bucket's two sides, level with the hug) and hug (pressed on
        the wall under the lip) joint targets; the robot faces the bucket from where it stands."""
        h = self.cfg.hug

        def solve():
            v, q = self.bucket.view, self.q()
            face = math.atan2(v.centre_xy[1] - q[1], v.centre_xy[0] - q[0])
            right = -np.array([-math.sin(face), math.cos(face)])  # the robot's right, seen from the bucket
            z = self.hug_height(v)
            fwd = [math.cos(face), math.sin(face), 0.0]
            R_r, R_l = tcp_rotation([-right[0], -right[1], 0.0], fwd), tcp_rotation([right[0], right[1], 0.0], fwd)
            base = v.centre_xy - heading(face) * h.hold_distance_m
            outside = v.outer_radius_m + h.pre_clearance_m
            pre = self.p.kinematics.solve_ik(
                self.nominal_seed(base, face, self.cfg.reach.seed_height_m),
                _targets(v.centre_xy, right, outside, z, R_r, R_l, h.pos_tol_m, h.rot_tol_rad))
            self.board.set("ik_result", pre)
            if not pre.success:
                return f"pre-hug IK: {pre.failure}"
            wall = v.inner_radius_m + h.wall_thickness_m - h.squeeze_m
            hold = self.p.kinematics.solve_ik(
                pre.q, _targets(v.centre_xy, right, wall, z, R_r, R_l, h.pos_tol_m, h.rot_tol_rad),
                movable=self.p.kinematics.joint_mask(base=False, yaw=False, height=False))
            self.board.set("ik_result", hold)
            if not hold.success:
                return f"hug IK: {hold.failure}"
            self.plan.update(kind="hug", pre=pre.q, hold=hold.q, fingers="close", release_arms=pre.q[ARM_SLICE].copy())
            return None

        return self._planner(name, solve)

    def hug_height(self, v) -> float:
        """TCP height of a hug: under the lip of a thick rim, just under the rim top of a thin one."""
        h = self.cfg.hug
        if v.graspable:  # thin rim: its lip is a few millimetres; the wall goes right up to it
            return float(v.rim_z - h.below_lip_m)
        lip = v.lip_bottom_m if np.isfinite(v.lip_bottom_m) else v.rim_z - h.lip_default_m
        return float(lip - h.below_lip_m)

    def plan_grasp(self, name: str = "PlanGrasp") -> GuardedAction:
        """Both grippers pointing down onto the rim at opposite points, fingers open across it,
        closing radially. The pair is the one with the least handle clutter, weighed against how
        far the base must turn to have the pair at its sides."""
        g = self.cfg.grasp

        def solve():
            v, q = self.bucket.view, self.q()
            theta = self.grasp_direction(v, q)
            right = np.array([math.cos(theta), math.sin(theta)])
            yaw = wrap_angle(theta + math.pi / 2)  # the right-hand grasp on the robot's right
            r = (v.inner_radius_m + v.outer_radius_m) / 2 + g.radial_offset_m
            R_r = tcp_rotation([0.0, 0.0, -1.0], [-right[0], -right[1], 0.0])
            R_l = tcp_rotation([0.0, 0.0, -1.0], [right[0], right[1], 0.0])
            base = v.centre_xy - heading(yaw) * g.hold_distance_m
            hold = self.p.kinematics.solve_ik(
                self.nominal_seed(base, yaw, self.cfg.reach.seed_height_m),
                _targets(v.centre_xy, right, r, v.rim_z - g.depth_m, R_r, R_l, g.pos_tol_m, g.rot_tol_rad))
            self.board.set("ik_result", hold)
            if not hold.success:
                return f"grasp IK: {hold.failure}"
            # The pre-grasp is the grasp posture with the body raised: the fingers come down
            # straight onto the rim by the height actuator alone (an arm-only descent from a
            # separate pre-grasp solve ran out of reach for deeper grasps).
            pre = hold.q.copy()
            pre[HEIGHT_JOINT] = min(pre[HEIGHT_JOINT] + g.pre_height_m, HEIGHT_LIMITS[1])
            self.plan.update(kind="grasp", pre=pre, hold=hold.q, fingers="open", release_arms=None)
            return None

        return self._planner(name, solve)

    def grasp_direction(self, v, q) -> float:
        """World direction (from the centre) of the right-hand grasp."""
        g = self.cfg.grasp
        robot_right = q[2] - math.pi / 2
        if v.sector_angles is None:
            return float(robot_right)
        n = len(v.sector_angles)
        clutter = v.handle_clutter + np.roll(v.handle_clutter, -n // 2)  # a sector and its opposite
        turn = np.abs([wrap_angle(a - robot_right) for a in v.sector_angles])
        cost = g.clutter_per_point * clutter + g.turn_per_rad * turn
        return float(v.sector_angles[int(np.argmin(cost))])

    def _planner(self, name: str, solve) -> GuardedAction:
        state = {}

        def start():
            self.p.plan.clear()
            state["why"] = None if self.bucket.seen else "bucket not seen"
            if state["why"] is None:
                state["why"] = solve()

        return GuardedAction(name, self.board, lambda: self.command(name, self.held_target()), lambda: "hold" in self.plan,
                    1, fail_fn=lambda: state["why"], on_start=start)

    # ------------------------------------------------------------------ reaching and holding
    def reach_pre(self, name: str = "ReachPrePose") -> GuardedAction:
        def done():
            return self.base_reached(self.plan["pre"]) and self.arms_reached(self.plan["pre"], self.cfg.reach.arm_rad)

        return GuardedAction(name, self.board, lambda: self.command(name, self.plan["pre"]), done, self.cfg.budgets.reach_steps)

    def take_hold(self, name: str = "TakeHold") -> GuardedAction:
        """Hug: press the hands onto the wall for a few steps. Grasp: lower the open fingers
        round the rim (by the height actuator), then close them for a few steps."""
        state = {}

        def start():
            state["steps"] = 0

        def command():
            state["steps"] += 1
            r = self.cfg.reach
            down = abs(self.q()[HEIGHT_JOINT] - self.plan["hold"][HEIGHT_JOINT]) <= r.height_m
            if self.plan["kind"] == "grasp" and down and self.arms_reached(self.plan["hold"], r.close_at_rad):
                self.plan["fingers"] = "close"
                state.setdefault("closing_from", state["steps"])
            return self.command(name, self.plan["hold"])

        def done():
            if self.plan["kind"] == "hug":
                return state["steps"] >= self.cfg.hug.squeeze_steps
            since = state.get("closing_from")
            return since is not None and state["steps"] - since >= self.cfg.grasp.close_steps

        def finish_if_done():
            if done():
                self.bucket.hold(self.q())
                self.plan["lift_from"] = float(self.q()[HEIGHT_JOINT])
                return True
            return False

        return GuardedAction(name, self.board, command, finish_if_done, self.cfg.budgets.hold_steps, on_start=start)

    def slipped(self) -> str | None:
        if self.bucket.held and self.bucket.drop_m > self.cfg.lift.slip_m:
            return f"bucket slipped ({self.bucket.drop_m * 100:.0f} cm below the hands)"
        return None

    def lift(self, name: str = "Lift") -> GuardedAction:
        lp = self.cfg.lift

        def goal() -> np.ndarray:
            t = self.plan["hold"].copy()
            t[HEIGHT_JOINT] = float(np.clip(self.plan["lift_from"] + lp.height_m, *HEIGHT_LIMITS))
            return t

        return GuardedAction(name, self.board, lambda: self.command(name, goal()),
                    lambda: abs(self.q()[HEIGHT_JOINT] - goal()[HEIGHT_JOINT]) <= lp.reached_m,
                    self.cfg.budgets.lift_steps, fail_fn=self.slipped)

    def carry(self, name: str = "Carry") -> GuardedAction:
        """Drive the held bucket's centre over the target, re-estimated every step."""
        c = self.cfg.carry

        def command():
            q = self.q()
            t = self.plan["hold"].copy()
            t[HEIGHT_JOINT] = self.held_target()[HEIGHT_JOINT]
            to_go = TARGET_XY - self.bucket.centre
            dist = float(np.linalg.norm(to_go))
            v = to_go / max(dist, 1e-9) * speed_towards(dist, c.speed_m_s, c.slow_gain_per_s, c.min_speed_m_s)
            t[0:2] = velocity_target(q, v, self.kp_xy())
            t[2] = self.plan["hold"][2]
            return self.command(name, t)

        def done():
            return self.bucket.seen and float(np.linalg.norm(TARGET_XY - self.bucket.centre)) <= c.stop_m

        return GuardedAction(name, self.board, command, done, self.cfg.budgets.carry_steps, fail_fn=self.slipped)

    def set_down(self, name: str = "SetDown") -> GuardedAction:
        """Lower the body until the bucket's bottom is just above the platform's top, then wait a
        few steps for it to settle."""
        s = self.cfg.set_down
        state = {}

        def start():
            q = self.held_target()
            standing = self.board.get("bucket_height_m")  # rim height above its bottom
            bottom = self.bucket.rim_z - standing
            t = q.copy()
            too_high = bottom - PLATFORM_TOP_Z - s.clearance_m
            t[HEIGHT_JOINT] = float(np.clip(q[HEIGHT_JOINT] - too_high, *HEIGHT_LIMITS))
            state.update(goal=t, settled=0)

        def done():
            if abs(self.q()[HEIGHT_JOINT] - state["goal"][HEIGHT_JOINT]) > s.reached_m:
                return False
            state["settled"] += 1
            return state["settled"] > s.settle_steps

        return GuardedAction(name, self.board, lambda: self.command(name, state["goal"]), done,
                    self.cfg.budgets.set_down_steps, on_start=start)

    def let_go(self, name: str = "LetGo") -> GuardedAction:
        """Hug: move the hands back out to the pre-hug spacing. Grasp: open the fingers, then raise
        the hands above the rim. The bucket stays where it was put."""
        r = self.cfg.release
        state = {}

        def start():
            self.bucket.let_go()
            t = self.held_target()
            if self.plan.get("kind") == "hug" and self.plan.get("release_arms") is not None:
                t[ARM_SLICE] = self.plan["release_arms"]
            self.plan["fingers"] = "open" if self.plan.get("kind") == "grasp" else "close"
            state.update(goal=t, steps=0)

        def command():
            state["steps"] += 1
            t = state["goal"].copy()
            if self.plan.get("kind") == "grasp" and state["steps"] > r.open_steps:
                t[HEIGHT_JOINT] = min(t[HEIGHT_JOINT] + r.raise_m, HEIGHT_LIMITS[1])
            return self.command(name, t)

        def done():
            if state["steps"] < r.open_steps:
                return False
            if self.plan.get("kind") == "grasp":
                raised = min(state["goal"][HEIGHT_JOINT] + r.raise_m, HEIGHT_LIMITS[1])
                return abs(self.q()[HEIGHT_JOINT] - raised) <= self.cfg.reach.height_m
            return self.arms_reached(state["goal"], r.open_arm_rad)

        return GuardedAction(name, self.board, command, done, self.cfg.budgets.release_steps, on_start=start)

    def back_off(self, name: str = "BackOff") -> GuardedAction:
        r = self.cfg.release
        state = {}

        def start():
            q = self.q()
            state["goal_xy"] = q[0:2] - heading(q[2]) * r.back_off_m
            state["t"] = self.held_target()

        def command():
            q = self.q()
            t = state["t"].copy()
            rest = state["goal_xy"] - q[0:2]
            dist = float(np.linalg.norm(rest))
            speed = speed_towards(dist, r.back_off_speed_m_s, r.back_off_slow_gain_per_s)
            t[0:2] = velocity_target(q, rest / max(dist, 1e-9) * speed, self.kp_xy())
            return self.command(name, t)

        def done():
            if float(np.linalg.norm(state["goal_xy"] - self.q()[0:2])) <= r.reached_m:
                self.board.set("hands_off", True)
                return True
            return False

        return GuardedAction(name, self.board, command, done, self.cfg.budgets.release_steps, on_start=start)

    def see_bucket(self, name: str = "SeeBucket") -> GuardedAction:
        return self.keep_target_until(name, lambda: self.bucket.seen, self.cfg.budgets.see_steps)

    # ------------------------------------------------------------------ conditions
    def delivered(self) -> bool:
        d = self.cfg.done
        if not self.bucket.seen or self.bucket.held or not self.board.get("hands_off", False):
            return False
        standing = self.board.get("bucket_height_m", None)
        on_platform = standing is not None and \
            abs(self.bucket.rim_z - (PLATFORM_TOP_Z + standing)) <= d.on_platform_tol_m
        return bool(on_platform and np.linalg.norm(self.bucket.centre - TARGET_XY) <= d.tolerance_m)

    def grasp_branch(self) -> bool:
        return bool(self.cfg.decision.grasp_thin_rims and self.bucket.graspable())

    def attempts_left(self) -> bool:
        return int(self.board.get("attempts", 0)) < self.cfg.done.max_attempts

    def count_attempt(self) -> None:
        self.board.increment("attempts")
        self.board.set("hands_off", False)
