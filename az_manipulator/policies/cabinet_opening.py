"""Leaves that open the target: pull a drawer; swing a door on its handle; push a door ajar
from behind its free edge. Each checks "open" from the point cloud (how far the front moved
from where it was when closed, as the seed did), and "at its limit" by a stall: the target no
longer follows a motion that keeps leading it.

The joint's range is not observable, and success needs 90 % of it: so a leaf pulls on until the
link stops (its limit), not to a fixed distance.
"""
from __future__ import annotations

import numpy as np
import py_trees

from az_manipulator.policies import cabinet_features as F
from az_manipulator.behavior.leaves import GuardedAction
from az_manipulator.policies.cabinet_motions import CabinetMotions

TANGENT_EPS_RAD = 1e-3  # step of the numerical tangent of a door arc


def _dt(mo: CabinetMotions) -> float:
    return mo.p.controller.config.dt_s


def _limit_reached(mo: CabinetMotions, node: GuardedAction, min_open: float, steps: int, eps: float) -> bool:
    """The target stopped although we keep leading it, and it is open enough to be at its limit."""
    s = mo.scene
    if node.steps < steps + 2 or s.progress is None or s.progress < min_open or not s.stalled(steps, eps):
        return False
    s.at_limit = True
    return True


def _stuck(mo: CabinetMotions, node: GuardedAction, min_open: float, steps: int, eps: float) -> str | None:
    s = mo.scene
    if node.steps > 2 * steps + 4 and s.stalled(2 * steps, eps) and (s.progress or 0.0) < min_open:
        return f"{s.kind} stuck at {s.progress or 0.0:.3f}"
    return None


# ====================================================================== drawer
def pull_drawer(mo: CabinetMotions, shared: dict) -> GuardedAction:
    """Pull straight back (-x, the drawer's axis). ``mode`` base: the base drives back with the arm
    frozen (the seed); arm: the TCP follows a line target and the whole-body IK moves base and arm."""
    name = "PullOpen"
    d = mo.cfg.drawer
    state: dict = {}
    node = None

    def start():
        X = mo.tcp()
        grasp = shared.get("grasp")
        state.update(pos=X[:3, 3].copy(), R=grasp[1] if grasp else X[:3, :3].copy(), s=0.0, q0=mo.held_target(),
                     open0=mo.scene.progress or 0.0)

    def travelled() -> float:
        return float(state["pos"][0] - mo.tcp()[0, 3])

    def command():
        # Lead from the hand and from the drawer front: at the drawer's limit the hand must stop
        # too, or it stretches the grip until the handle slips out.
        opened = (mo.scene.progress or 0.0) - state["open0"]
        state["s"] = min(state["s"] + d.pull_speed_m_s * _dt(mo), travelled() + d.lead_m, opened + 2 * d.lead_m,
                         d.max_travel_m)
        if d.mode == "base":
            q = state["q0"].copy()
            q[0] -= state["s"]  # world -x: the drawer's axis
            return mo.hold_cmd(name, q, "close")
        return mo.reach_cmd(name, state["pos"] - np.array([state["s"], 0.0, 0.0]), state["R"], "close")

    def done():
        return _limit_reached(mo, node, d.min_open_m, d.stall_steps, d.stall_m)

    def fail():
        opened = (mo.scene.progress or 0.0) - state["open0"]
        if d.slip_check and (not mo.holding() or travelled() - opened > d.slip_m):
            return f"handle slipped at opening {mo.scene.progress or 0.0:.3f} m (hand {travelled():.3f} m back)"
        if mo.ik_failing(state):
            return "pull target unreachable"
        return _stuck(mo, node, d.min_open_m, d.stall_steps, d.stall_m)

    node = GuardedAction(name, mo.board, command, done, mo.cfg.tree.pull_steps, fail_fn=fail, on_start=start)
    return node


# ====================================================================== door
def _bearing(p: np.ndarray, hinge: F.Hinge) -> float:
    return float(np.arctan2(p[1] - hinge.y_m, p[0] - hinge.x_m))


def _wrap(a: float) -> float:
    return float(np.angle(np.exp(1j * a)))


def swing_door(mo: CabinetMotions, shared: dict, until_rad: float) -> GuardedAction:
    """Open the door on its handle. ``mode`` arc: the hand is led round the estimated hinge a
    little ahead of where the door is (each target is the hand's own position turned by a lead,
    so an error in the hinge estimate is not forced onto the handle); base: the base drives
    diagonally back and away from the hinge, arm frozen (the seed)."""
    name = "SwingOpen"
    d = mo.cfg.door
    state: dict = {}
    node = None

    def start():
        s = mo.scene
        X = mo.tcp()
        theta0 = s.progress or 0.0
        grasp = shared.get("grasp")
        R = grasp[1] if grasp else X[:3, :3]
        # A pinch (fingers stopped on the part, and no knob behind them) holds by friction only.
        pinched = (mo.board.get("finger_width") >= mo.cfg.motion.min_hold_width_m and s.handle is not None
                   and not s.handle.is_round(mo.cfg.handle.round_ratio))
        speed, lead = (d.pinch_speed_rad_s, d.pinch_lead_rad) if pinched else (d.pull_speed_rad_s, d.lead_rad)
        state.update(theta0=theta0, bearing0=_bearing(X[:3, 3], s.hinge), q0=mo.held_target(), s=0.0,
                     R_closed=F.rot_z(-s.hinge.open_sign * theta0) @ R, cmd=theta0, pinched=pinched, speed=speed,
                     lead=lead)

    def hand_angle() -> float:
        h = mo.scene.hinge
        return state["theta0"] + h.open_sign * _wrap(_bearing(mo.tcp()[:3, 3], h) - state["bearing0"])

    def command():
        h = mo.scene.hinge
        if d.mode == "base":
            away = -np.sign(h.y_m) if h.y_m != 0 else 1.0  # away from the hinge's side
            direction = np.array([-np.cos(d.diagonal_rad), away * np.sin(d.diagonal_rad)])
            state["s"] += d.base_speed_m_s * _dt(mo)
            q = state["q0"].copy()
            q[0:2] += direction * state["s"]
            return mo.hold_cmd(name, q, "close")
        theta = hand_angle()
        door = mo.scene.progress if mo.scene.progress is not None else theta
        # Lead from the hand and from the door: at the door's limit the hand must stop too, or
        # it stretches the grip until the handle slips out.
        state["cmd"] = min(state["cmd"] + state["speed"] * _dt(mo), theta + state["lead"], door + 2 * state["lead"],
                           until_rad + state["lead"])
        # Never stand still behind the command: a hand sliding along a pinched plate reads as
        # ahead of the door, and a zero lead would stall a door that is still free to turn.
        lead = max(state["cmd"] - theta, 0.5 * state["lead"] if door < until_rad else 0.0)
        pos = F.rotate_about_hinge(mo.tcp()[:3, 3], h, lead)
        R = F.rot_z(h.open_sign * (theta + (0.0 if state["pinched"] else lead))) @ state["R_closed"]
        return mo.reach_cmd(name, pos, R, "close", loose=2.0, yaw=d.arc_yaw_free)

    def done():
        s = mo.scene
        if s.progress is not None and s.progress >= until_rad:
            return True
        return _limit_reached(mo, node, d.min_open_rad, d.stall_steps, d.stall_rad)

    def fail():
        s = mo.scene
        ahead = (hand_angle() - (s.progress if s.progress is not None else hand_angle())) * s.hinge.width_m
        if not mo.holding() or ahead > d.slip_m:
            return f"handle slipped at {mo.scene.progress or 0.0:.2f} rad (hand {hand_angle():.2f} rad)"
        if mo.ik_failing(state):
            return f"swing target unreachable at {mo.scene.progress or 0.0:.2f} rad"
        return _stuck(mo, node, d.min_open_rad, d.stall_steps, d.stall_rad)

    node = GuardedAction(name, mo.board, command, done, d.max_pull_steps, fail_fn=fail, on_start=start)
    return node


class _PushGeometry:
    """Points behind the door's free edge, in the closed door's frame, turned to the door's angle."""

    def __init__(self, mo: CabinetMotions):
        s, d = mo.scene, mo.cfg.door
        h = s.hinge
        self.hinge, self.sign = h, h.open_sign  # the free edge lies at y = hinge + open_sign * width
        z = s.handle_z
        free = lambda r: h.y_m + h.open_sign * r  # noqa: E731
        front = h.x_m - d.panel_thickness_m
        self.side = np.array([front - d.push_out_m, free(h.width_m + d.push_out_m), z])
        self.out = np.array([h.x_m + d.push_offset_m, free(h.width_m + d.push_out_m), z])
        self.contact = np.array([h.x_m + d.push_offset_m, free(h.width_m - d.push_inset_m), z])
        # The hand points along the panel towards the hinge, its wide side upright (fits the gap).
        inward = np.array([0.0, -h.open_sign, 0.0])
        self.R_closed = F.grasp_rotation(inward, np.array([0.0, 0.0, 1.0]), None)

    def at(self, p: np.ndarray, angle: float) -> np.ndarray:
        return F.rotate_about_hinge(p, self.hinge, angle)

    def rotation(self, angle: float, current: np.ndarray) -> np.ndarray:
        R = F.rot_z(self.sign * angle) @ self.R_closed
        flipped = np.column_stack([-R[:, 0], -R[:, 1], R[:, 2]])  # the symmetric hand: nearer roll
        return flipped if np.trace(current.T @ flipped) > np.trace(current.T @ R) else R

    def tangent(self, angle: float) -> np.ndarray:
        a, b = self.at(self.contact, angle), self.at(self.contact, angle + TANGENT_EPS_RAD)
        t = (b - a)[:2]
        return t / np.linalg.norm(t)


def push_door(mo: CabinetMotions, suffix: str = "") -> py_trees.behaviour.Behaviour:
    """Go round the free edge of an ajar door and push its back face: the hand follows an arc
    (default), or the arm is frozen and the base drives along the arc's tangent (the seed's pry)."""
    d = mo.cfg.door
    state: dict = {}

    def start_round():
        state["geo"] = _PushGeometry(mo)
        state["theta0"] = mo.scene.progress or 0.0
        state["R"] = state["geo"].rotation(state["theta0"], mo.tcp()[:3, :3])
        state["waypoints"] = [state["geo"].side, state["geo"].out]
        state["wp"] = 0
        state["carrot"] = {}

    def round_target():
        g = state["geo"]
        return g.at(state["waypoints"][state["wp"]], state["theta0"]), state["R"]

    def round_cmd():
        pos, R = round_target()
        if mo.reached(pos, R, scale=2.0) and state["wp"] < len(state["waypoints"]) - 1:
            state["wp"] += 1
            pos, R = round_target()
        return mo.reach_cmd(f"GoRoundEdge{suffix}", *mo.step_toward(state["carrot"], pos, R), "close")

    def round_done():
        return state["wp"] == len(state["waypoints"]) - 1 and mo.reached(*round_target(), scale=2.0)

    go_round = GuardedAction(f"GoRoundEdge{suffix}", mo.board, round_cmd, round_done, d.max_push_steps // 2,
                             on_start=start_round)

    def behind_target():
        return state["geo"].at(state["geo"].contact, state["theta0"]), state["R"]

    reach_behind = GuardedAction(f"ReachBehindDoor{suffix}", mo.board,
                                 lambda: mo.reach_cmd(f"ReachBehindDoor{suffix}",
                                                      *mo.step_toward(state["carrot"], *behind_target()), "close"),
                                 lambda: mo.reached(*behind_target(), scale=2.0), d.max_push_steps // 3)

    push_state: dict = {}
    push = None

    def start_push():
        push_state.update(cmd=mo.scene.progress or state["theta0"], q0=mo.held_target(), base=mo.held_target()[0:2].copy())

    def push_cmd():
        g = state["geo"]
        theta = mo.scene.progress if mo.scene.progress is not None else push_state["cmd"]
        if d.push_with_base:
            # Lead-limited like the arc: the base stops when the door stops following it.
            step = d.base_speed_m_s * _dt(mo)
            travelled = float(np.linalg.norm(push_state["base"] - push_state["q0"][0:2]))
            allowed = (theta - state["theta0"] + d.push_lead_rad) * g.hinge.width_m
            if travelled < allowed:
                push_state["base"] = push_state["base"] + g.tangent(theta) * step
            q = push_state["q0"].copy()
            q[0:2] = push_state["base"]
            return mo.hold_cmd(f"PushDoor{suffix}", q, "close")
        push_state["cmd"] = min(push_state["cmd"] + d.push_speed_rad_s * _dt(mo), theta + d.push_lead_rad,
                                d.goal_rad + d.push_lead_rad)
        a = push_state["cmd"]
        return mo.reach_cmd(f"PushDoor{suffix}", g.at(g.contact, a), g.rotation(a, mo.tcp()[:3, :3]), "close",
                            loose=2.0)

    def push_done():
        s = mo.scene
        if s.progress is not None and s.progress >= d.goal_rad:
            return True
        return _limit_reached(mo, push, d.min_open_rad, d.stall_steps, d.stall_rad)

    def push_fail():
        if mo.ik_failing(push_state):
            return f"push target unreachable at {mo.scene.progress or 0.0:.2f} rad"
        return None

    push = GuardedAction(f"PushDoor{suffix}", mo.board, push_cmd, push_done, d.max_push_steps, fail_fn=push_fail,
                         on_start=start_push)
    return py_trees.composites.Sequence(f"PushOpen{suffix}", memory=True, children=[go_round, reach_behind, push])
