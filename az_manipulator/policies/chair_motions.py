"""The PushChair policy's motions as tree leaves: see the chair, hug it, engage, carry it to the
target, let go, hold still. Each builder returns one leaf over the policy's board; the tree in
:mod:`az_manipulator.policies.push_chair` composes them.

Every leaf publishes a joint target (:class:`MotionCommand` with ``joint_target``): the hands'
posture comes from one dual-arm IK solve (:class:`PostureSolver`), and the base is driven by
velocity targets computed here from what is perceived, so each step is a feedback step.
"""
from __future__ import annotations

import numpy as np

from az_manipulator.behavior.leaves import GuardedAction
from az_manipulator.policies.dual_arm import DualArmMotions
from az_manipulator.policies.chair_bucket_motion import (ARM_SLICE, HEIGHT_JOINT, heading, speed_towards,
                                                         to_robot, velocity_target, wrap_angle, yaw_target)

FINGERS_CLOSED = {"right": "close", "left": "close"}  # closed fingers: a flat, rigid hand to push with
TARGET_XY = np.zeros(2)  # the task's target: the origin (a fact of the task, not perceived)


class ChairMotions(DualArmMotions):
    """Leaf builders bound to one policy (its board, tracker, posture and config)."""

    @property
    def chair(self):
        return self.p.tracker  # looked up per call: reset() makes a new tracker

    def fingers(self) -> dict:
        return dict(FINGERS_CLOSED)

    def with_posture(self, q_target: np.ndarray) -> np.ndarray:
        """The hug posture's arms and body height (arms as they are while no posture is chosen)."""
        if self.p.hug_arms is not None:
            q_target[ARM_SLICE] = self.p.hug_arms
        q_target[HEIGHT_JOINT] = self.cfg.hug.body_height_m
        return q_target

    def distance_to_target(self) -> float:
        return float(np.linalg.norm(self.chair.centre - TARGET_XY)) if self.chair.seen else float("inf")

    def chair_ahead(self) -> np.ndarray | None:
        """The chair centre in the robot frame (x ahead, y left)."""
        return None if not self.chair.seen else to_robot(self.q(), self.chair.centre)

    # ------------------------------------------------------------------ leaves
    def see_chair(self, name: str = "SeeChair") -> GuardedAction:
        return self.keep_target_until(name, lambda: self.chair.seen, self.cfg.budgets.see_steps)

    def target_off_line(self) -> float:
        """Angle between the line robot -> chair and the line chair -> target (0: pushed straight)."""
        q = self.q()
        to_chair = self.chair.centre - q[0:2]
        to_target = TARGET_XY - self.chair.centre
        return abs(wrap_angle(float(np.arctan2(to_target[1], to_target[0]) - np.arctan2(to_chair[1], to_chair[0]))))

    def go_behind(self, name: str = "GoBehind") -> GuardedAction:
        """Circle the chair (arms still in their start pose, clear of it) to its far side from the
        target; skipped when the target is already nearly straight ahead, or the chair is near it."""
        g, a = self.cfg.go_behind, self.cfg.approach
        state = {}

        def start():
            state["needed"] = bool(g.enabled and self.chair.seen and self.distance_to_target() >= g.min_distance_m
                                   and self.target_off_line() > g.max_angle_rad)

        def done():
            return (not state["needed"]) or (self.chair.seen and self.target_off_line() <= g.done_angle_rad)

        def command():
            q, c = self.q(), self.chair.centre
            rel = q[0:2] - c
            radius = max(float(np.linalg.norm(rel)), g.radius_min_m)
            bearing = float(np.arctan2(rel[1], rel[0]))
            behind = float(np.arctan2(c[1] - TARGET_XY[1], c[0] - TARGET_XY[0]))  # target -> chair, extended
            waypoint_bearing = bearing + float(np.clip(wrap_angle(behind - bearing), -g.step_rad, g.step_rad))
            waypoint = c + radius * heading(waypoint_bearing)
            rest = waypoint - q[0:2]
            dist = float(np.linalg.norm(rest))
            t = self.held_target()
            t[0:2] = velocity_target(q, rest / max(dist, 1e-9) * min(g.speed_m_s, 3.0 * dist), self.kp_xy())
            face = float(np.arctan2(-rel[1], -rel[0]))
            t[2] = yaw_target(q, face, a.free_turn_rate_rad_s, self.kp_yaw())
            return self.command(name, t)

        return GuardedAction(name, self.board, command, done, self.cfg.budgets.go_behind_steps, on_start=start)

    def hug_posture(self, name: str = "HugPosture") -> GuardedAction:
        """Face the chair and bring both hands down beside it, the body at hugging height. The
        narrowest hand spacing whose sweep is clear of the chair is chosen (and kept for this hug);
        while none is clear, the base turns to face the chair and, if it is close, backs away."""
        a, h = self.cfg.approach, self.cfg.hug

        def start():
            self.p.hug_arms = None

        def choose() -> None:
            if self.p.hug_arms is not None:
                return
            reach = self.board.get("chair_half_width_m", 0.0)
            for lateral in sorted(self.p.hug_postures):
                if lateral - a.sweep_margin_m > reach:
                    self.p.hug_arms = self.p.hug_postures[lateral]
                    self.board.set("hug_lateral_m", lateral)
                    return

        def command():
            q, ahead = self.q(), self.chair_ahead()
            choose()
            t = self.held_target()
            if ahead is not None:
                want = float(q[2] + np.arctan2(ahead[1], ahead[0]))
                t[2] = yaw_target(q, want, self.cfg.approach.free_turn_rate_rad_s, self.kp_yaw())
            t[0:2] = q[0:2]
            if self.p.hug_arms is None:  # arms keep their joints until a way is clear
                if self.board.get("chair_nearest_m", np.inf) < a.sweep_clearance_m:
                    t[0:2] = velocity_target(q, -heading(q[2]) * a.back_off_speed_m_s, self.kp_xy())
                return self.command(name, t)
            return self.command(name, self.with_posture(t))

        def done():
            q, ahead = self.q(), self.chair_ahead()
            if self.p.hug_arms is None or ahead is None:
                return False
            facing = abs(float(np.arctan2(ahead[1], ahead[0]))) <= a.face_tol_rad
            arms = np.max(np.abs(q[ARM_SLICE] - self.p.hug_arms)[self.p.arm_joint_mask]) <= h.reached_rad
            return facing and arms and abs(q[HEIGHT_JOINT] - h.body_height_m) <= h.height_tol_m

        def fail():
            return None if self.p.hug_postures else "no IK solution for any hug posture"

        return GuardedAction(name, self.board, command, done, self.cfg.budgets.hug_steps, fail_fn=fail, on_start=start)

    def engage(self, name: str = "Engage") -> GuardedAction:
        """Drive forward, facing the chair, until its back meets the body column: then the chair
        is between the arms and moves with the robot. Met: its rear (or its seat-view centre) is
        as close as the body, or the base keeps advancing while the chair keeps its place ahead."""
        a = self.cfg.approach
        history: list = []

        def start():
            history.clear()

        def engaged() -> bool:
            rear = self.board.get("chair_rear_ahead_m", np.nan)
            seat = self.board.get("seat_ahead_m", np.nan)  # the seat seen from above: hugged
            if (np.isfinite(rear) and rear <= a.engaged_rear_m) or (np.isfinite(seat) and seat <= a.engaged_centre_m):
                return True
            ahead = self.chair_ahead()
            history.append((self.q()[0:2].copy(), np.nan if ahead is None else float(ahead[0])))
            if len(history) <= a.contact_steps:
                return False
            (xy0, x0), (xy1, x1) = history[-a.contact_steps - 1], history[-1]
            advanced = float(np.linalg.norm(xy1 - xy0)) >= a.contact_advance_m
            within_reach = not np.isfinite(rear) or rear <= a.contact_max_rear_m
            kept_place = np.isfinite(x0) and np.isfinite(x1) and abs(x1 - x0) <= a.contact_still_m
            return bool(advanced and within_reach and kept_place)

        def command():
            q, ahead = self.q(), self.chair_ahead()
            if ahead is None or self.p.hug_arms is None:
                return None
            t = self.with_posture(self.held_target())
            want = float(q[2] + np.arctan2(ahead[1], ahead[0]))
            t[2] = yaw_target(q, want, self.cfg.approach.free_turn_rate_rad_s, self.kp_yaw())
            rear = self.board.get("chair_rear_ahead_m", np.nan)
            gap = (rear - a.engaged_rear_m) if np.isfinite(rear) else (ahead[0] - a.engaged_centre_m)
            speed = speed_towards(max(gap, 0.0), a.engage_speed_m_s, a.engage_slow_gain_per_s, a.engage_min_speed_m_s)
            t[0:2] = velocity_target(q, heading(q[2]) * speed, self.kp_xy())
            return self.command(name, t)

        return GuardedAction(name, self.board, command, engaged, self.cfg.budgets.engage_steps, on_start=start)

    def take_hold(self) -> None:
        """From here on the chair moves with the robot; remember how far ahead it sits."""
        self.chair.hold(self.q())
        ahead = self.chair_ahead()
        self.board.set("engaged_ahead_m", float(ahead[0]) if ahead is not None else None)

    def carry(self, name: str = "Carry") -> GuardedAction:
        """Drive the hugged chair's centre to the target, re-estimated every step; turn so the chair
        goes ahead of the base (pushed by the body, not dragged sideways by one hand)."""
        c = self.cfg.carry

        def command():
            q, ahead = self.q(), self.chair_ahead()
            if ahead is None:
                return None
            t = self.with_posture(self.held_target())
            to_go = TARGET_XY - self.chair.centre
            dist = float(np.linalg.norm(to_go))
            speed = speed_towards(dist, c.speed_m_s, c.slow_gain_per_s, c.min_speed_m_s)
            if c.sideways_slowdown:
                along = float(to_go @ heading(q[2])) / max(dist, 1e-9)
                speed *= max(c.min_speed_share, along)
            v = to_go / max(dist, 1e-9) * speed
            keep = self.board.get("engaged_ahead_m", None)
            if keep is not None:  # the chair drifting ahead of the body: catch up, keep it hugged
                v = v + heading(q[2]) * c.keep_contact_gain * max(0.0, float(ahead[0]) - keep)
            t[0:2] = velocity_target(q, v, self.kp_xy())
            if c.turn_to_target and dist > c.turn_min_dist_m:
                t[2] = yaw_target(q, float(np.arctan2(to_go[1], to_go[0])), c.turn_rate_rad_s, self.kp_yaw())
            else:
                t[2] = q[2]
            return self.command(name, t)

        state = {}

        def start():
            state["tilted"] = 0

        def fail():
            tilt = self.chair.tilt_rad
            state["tilted"] = state["tilted"] + 1 if np.isfinite(tilt) and tilt > c.max_tilt_rad else 0
            if state["tilted"] >= c.tilt_steps:
                return f"chair tilting ({np.degrees(tilt):.0f} deg)"
            a, ahead = self.cfg.approach, self.chair_ahead()
            if ahead is not None and ahead[0] > a.lost_m:
                return "chair left behind"
            if ahead is not None and abs(ahead[1]) > a.lost_sideways_m:
                return "chair slipped out sideways"
            if "seat" in self.cfg.belief.sources and self.chair.steps_without_seat >= a.lost_unseen_steps:
                return f"seat out of view for {self.chair.steps_without_seat} steps: chair lost"
            return None

        return GuardedAction(name, self.board, command, lambda: self.distance_to_target() <= c.stop_m,
                    self.cfg.budgets.carry_steps, fail_fn=fail, on_start=start)

    def back_off(self, name: str = "BackOff") -> GuardedAction:
        """Let go: back straight out of the hug (the hands slide back along the chair's sides) and
        wait for the chair to come to rest."""
        s = self.cfg.settle
        state = {}

        def start():
            self.chair.let_go()
            q = self.q()
            state["goal"] = q[0:2] - heading(q[2]) * s.back_off_m
            state["yaw"] = float(q[2])

        def command():
            q = self.q()
            t = self.with_posture(self.held_target())
            rest = state["goal"] - q[0:2]
            dist = float(np.linalg.norm(rest))
            v = rest / max(dist, 1e-9) * speed_towards(dist, s.back_off_speed_m_s, s.back_off_slow_gain_per_s)
            t[0:2] = velocity_target(q, v, self.kp_xy())
            t[2] = state["yaw"]
            return self.command(name, t)

        def done():
            backed = float(np.linalg.norm(state["goal"] - self.q()[0:2])) <= s.backed_off_m
            if backed and self.chair.still(s.still_m):
                self.board.set("hands_off", True)
                return True
            return False

        return GuardedAction(name, self.board, command, done, self.cfg.budgets.settle_steps, on_start=start)

    def placed(self) -> bool:
        """The chair rests within tolerance of the target (and, when the policy lets go, is free)."""
        s = self.cfg.settle
        if not self.chair.seen or (s.release and not self.board.get("hands_off", False)):
            return False
        return self.distance_to_target() <= s.tolerance_m and self.chair.still(s.still_m)

    def hands_on(self) -> None:
        self.board.set("hands_off", False)

    def attempts_left(self) -> bool:
        return int(self.board.get("attempts", 0)) <= self.cfg.settle.max_nudges

    def count_attempt(self) -> None:
        self.board.increment("attempts")
