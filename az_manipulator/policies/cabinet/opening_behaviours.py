"""Behaviours that open the target: pull a drawer; swing a door on its handle; push a door ajar
from behind its free edge. Each checks "open" from the point cloud (how far the front moved
from where it was when closed, as the seed did), and "at its limit" by a stall: the target no
longer follows a motion that keeps leading it.

The joint's range is not observable, and success needs 90 % of it: so a behaviour pulls on until
the link stops (its limit), not to a fixed distance. Where the seed's motion differs (the base
drives, the arm is frozen), it is its own class; the tree picks one from the config's ``Literal``
field (``drawer.pull``, ``door.swing``, ``door.push``).
"""
from __future__ import annotations

import numpy as np

from az_manipulator.behavior.behaviours import ConditionBehaviour
from az_manipulator.behavior.leaves import MotionCommand
from az_manipulator.planar import turn_between
from az_manipulator.policies.cabinet.behaviours import (FINGER_WIDTH, FINGERS_STILL_M, IK_RESULT, TCP_SPEED,
                                                        ApproachRamp, CabinetBehaviour, CabinetMotion, CloseGripper,
                                                        IkFailureStreak)
from az_manipulator.policies.cabinet.clearance import points_in_hand
from az_manipulator.policies.cabinet.config import DoorParams
from az_manipulator.policies.cabinet.episode import PushPlan
from az_manipulator.policies.cabinet.opening import (EdgeGripGeometry, PushGeometry, bearing_about_hinge, edge_gap_m,
                                                     gap_angle, hinge_rotation, radius_from_hinge, rotate_about_hinge)
from az_manipulator.robot_geometry import BASE_XY, OPEN_FINGER_WIDTH_M


PINCH_CLOSED_FURTHER_M = 0.004  # a pinch's fingers closed this much past where they stopped: the part slid out
PINCH_LOST_M = 0.015  # ... this much: it is out of them (a squeeze at a door's limit closed them at most 7 mm)


class OpeningMotion(CabinetMotion):
    """A motion that leads the target open. Per tick, :meth:`observe` records what the tick
    found (the target at its limit on the episode; one more IK result in the failure streak),
    then :meth:`done` / :meth:`failure` read it:

    - done: :meth:`goal_reached`, or the target stalled although led, open beyond ``min_open``;
    - failure: :meth:`slipped`, the IK failing ``IK_FAILURE_STREAK`` ticks running, or (where
      ``STUCK_FAILS``) stalled short of ``min_open``.
    """

    STUCK_FAILS = True
    WHAT = "target"  # for the messages

    def __init__(self, name, board, robot, cfg, budget_steps: int, min_open: float, stall_steps: int,
                 stall_eps: float):
        super().__init__(name, board, robot, cfg, budget_steps)
        self.min_open, self.stall_steps, self.stall_eps = min_open, stall_steps, stall_eps
        self.ik = IkFailureStreak()

    # ------------------------------------------------------------------ pure questions
    def progress(self) -> float | None:
        return self.episode.progress

    def goal_reached(self) -> bool:
        return False

    def limit_reached(self) -> bool:
        """The target stopped although we keep leading it, and it is open enough to be at its limit."""
        p = self.progress()
        return (self.steps >= self.stall_steps + 2 and p is not None and p >= self.min_open
                and self.episode.stalled(self.stall_steps, self.stall_eps) and not self.grip_lost()
                and self.leading())

    def leading(self) -> bool:
        """The robot still leads the target (a stall while it cannot is no limit)."""
        return True

    def grip_lost(self) -> bool:
        """The target stopped because the hand lost it, not at a limit (a stall then is no limit)."""
        return False

    def slipped(self) -> str | None:
        return None

    def stuck(self) -> str | None:
        e = self.episode
        if self.steps > 2 * self.stall_steps + 4 and e.stalled(2 * self.stall_steps, self.stall_eps) \
                and (e.progress or 0.0) < self.min_open:
            return f"{e.kind} stuck at {e.progress or 0.0:.3f}"
        return None

    def unreachable(self) -> str:
        return f"{self.WHAT} target unreachable"

    # ------------------------------------------------------------------ MotionBehaviour hooks
    def observe(self) -> None:
        if self.goal_reached():
            return
        if self.limit_reached():
            self.episode.mark_at_limit()
            return
        if self.slipped() is None:
            self.ik.count(self.read(IK_RESULT))

    def done(self) -> bool:
        return self.goal_reached() or self.limit_reached()

    def failure(self) -> str | None:
        reason = self.slipped()
        if reason:
            return reason
        if self.ik.failing:
            return self.unreachable()
        return self.stuck() if self.STUCK_FAILS else None


# ====================================================================== drawer
class PullDrawer(OpeningMotion):
    """Pull straight back (-x, the drawer's axis), the pull target led from the hand and from
    the drawer front: at the drawer's limit the hand must stop too, or it stretches the grip
    until the handle slips out."""

    WHAT = "pull"

    def __init__(self, name, board, robot, cfg):
        d = cfg.drawer
        super().__init__(name, board, robot, cfg, cfg.tree.pull_steps, d.min_open_m, d.stall_steps, d.stall_m)
        self.p_W0 = self.R_WG = self.q0 = None  # hand and joint target when the pull started
        self.s_m = 0.0  # commanded travel
        self.open0_m = 0.0  # drawer opening when the pull started
        self.pinched = False
        self.width0_m = 0.0  # finger opening when the pull started
        self.speed_m_s = self.lead_m = 0.0  # this pull's pace and lead (a pinch: gentler)

    def start(self) -> None:
        X, d, e = self.X_WG(), self.cfg.drawer, self.episode
        grasp = e.X_WG_grasp
        self.p_W0 = X[:3, 3].copy()
        self.R_WG = grasp[1] if grasp else X[:3, :3].copy()
        self.s_m, self.q0, self.open0_m = 0.0, self.held_target(), e.progress or 0.0
        # Fingers stopped on a bar with no room behind it to hook (real handles often stand only
        # 1-2 cm off the front), not round a knob's post: a pinch, held by friction only. Pull it
        # gently, and judge a stall by the gentler pull's pace.
        self.width0_m = self.read(FINGER_WIDTH)
        g = e.grasp(self.grasp_index())
        self.pinched = self.fingers_on_part(self.width0_m) and g is not None and not g.room_to_hook
        gentle = self.pinched and d.pinch_pull
        self.speed_m_s = d.pinch_speed_m_s if gentle else d.pull_speed_m_s
        self.lead_m = d.lead_m
        self.stall_eps = d.pinch_stall_m if gentle else d.stall_m

    def travelled(self) -> float:
        return float(self.p_W0[0] - self.X_WG()[0, 3])

    def opened(self) -> float:
        return (self.episode.progress or 0.0) - self.open0_m

    def grip_lost(self) -> bool:
        """A pinch whose fingers closed past the bar, or a hand halfway to a slip ahead of the front."""
        d = self.cfg.drawer
        if not d.slip_check:
            return False
        fingers_closed = self.pinched and self.read(FINGER_WIDTH) < self.width0_m - PINCH_CLOSED_FURTHER_M
        return fingers_closed or self.travelled() - self.opened() > d.slip_m / 2

    def slipped(self) -> str | None:
        d = self.cfg.drawer
        if d.slip_check and (not self.holding() or self.travelled() - self.opened() > d.slip_m):
            return f"handle slipped at opening {self.episode.progress or 0.0:.3f} m (hand {self.travelled():.3f} m back)"
        return None

    def advance(self) -> None:
        self.s_m = min(self.s_m + self.speed_m_s * self.robot.dt_s, self.travelled() + self.lead_m,
                       self.opened() + 2 * self.lead_m, self.cfg.drawer.max_travel_m)


class PullDrawerWholeBody(PullDrawer):
    """The TCP follows a line target; the whole-body IK moves base and arm."""

    def command(self) -> MotionCommand:
        self.advance()
        return self.reach_cmd(self.p_W0 - np.array([self.s_m, 0.0, 0.0]), self.R_WG, "close")


class PullDrawerByBase(PullDrawer):
    """The seed's pull: the base drives back, the arm frozen at its joint target."""

    def command(self) -> MotionCommand:
        self.advance()
        q = self.q0.copy()
        q[BASE_XY.start] -= self.s_m  # base x: world -x is the drawer's axis
        return self.hold_cmd(q, "close")


PULL_DRAWER = {"whole_body": PullDrawerWholeBody, "base": PullDrawerByBase}


# ====================================================================== door, on its handle
def pinch_pace(d: DoorParams, radius_m: float) -> tuple[float, float]:
    """(angle rate, lead) of a swing held by a pinch, the hand ``radius_m`` from the hinge.

    ``angular``: ``pinch_speed_rad_s``. ``handle``: the fastest of that, the rate that moves the
    handle at ``pinch_speed_m_s`` (at 0.4 rad/s a 25 cm door's handle crawls at 9 cm/s, a 70 cm
    door's runs at 26 cm/s: a narrow door may turn faster) and ``pinch_wide_rate_per_m`` x the
    radius (the damping torque a turn costs pulls a wide door's handle less: a 77 cm door to pi
    needs more than 0.4 rad/s in the time left), at most ``pull_speed_rad_s``; the lead stays the
    same in time."""
    if d.pinch_pace == "angular":
        return d.pinch_speed_rad_s, d.pinch_lead_rad
    r = max(radius_m, 1e-3)
    rate = min(max(d.pinch_speed_rad_s, d.pinch_speed_m_s / r, d.pinch_wide_rate_per_m * r), d.pull_speed_rad_s)
    return rate, d.pinch_lead_rad * rate / d.pinch_speed_rad_s


def squeeze_factor(d: DoorParams, width_m: float) -> float:
    """The share of a pinch's pace its grip allows: the finger drives (target shut) squeeze with
    a force proportional to the opening they stopped at, and friction holds a pull proportional to
    the squeeze, so a part narrower than ``pinch_full_width_m`` is turned proportionally slower."""
    if d.pinch_full_width_m <= 0:
        return 1.0
    return float(np.clip(width_m / d.pinch_full_width_m, 0.0, 1.0))


# A TCP axis within this of a horizontal hinge's axis: the hand holds a bar along the hinge and may
# turn about it (the arm cannot pitch a hand down far enough to follow a flap past ~1 rad).
FREE_ABOUT_HINGE_RAD = 0.3


def axis_along_hinge(R_WG: np.ndarray, hinge) -> np.ndarray | None:
    """The TCP-frame axis (x: along a bar across the fingers, or y: the closing axis) parallel
    to a horizontal hinge, or None (a vertical hinge: the hand turns with the door)."""
    if hinge.vertical:
        return None
    k = int(np.argmax(np.abs(R_WG[1, :2])))  # the hinge runs along world y
    if abs(R_WG[1, k]) < np.cos(FREE_ABOUT_HINGE_RAD):
        return None
    return np.eye(3)[k]


FINGERS_SETTLED_STEPS = 3  # finger opening still this many steps running: settled on the part


class FingerWatch:
    """A pinch's finger opening over a swing: where the fingers settled on the part (still for
    ``FINGERS_SETTLED_STEPS``; they may still be closing when the swing starts), and whether they
    closed ``PINCH_CLOSED_FURTHER_M`` past it since: the part is sliding out of them, seen steps
    before the hand gets the full ``slip_m`` ahead of the door (which has stopped by then); the
    swing counts it once the hand is halfway there. And the narrowest opening seen: fingers forced
    open from it (:meth:`SwingDoor.forced_open`)."""

    def __init__(self):
        self.settled_m: float | None = None
        self.narrowest_m: float | None = None  # the narrowest opening seen (a wedge forces them open from it)
        self.prev_m: float | None = None
        self.still_steps = 0
        self.closed_further = False
        self.lost = False  # closed PINCH_LOST_M past where they settled

    def see(self, width_m: float) -> None:
        still = self.prev_m is not None and abs(width_m - self.prev_m) < FINGERS_STILL_M
        self.still_steps = self.still_steps + 1 if still else 0
        self.prev_m = width_m
        self.narrowest_m = width_m if self.narrowest_m is None else min(self.narrowest_m, width_m)
        if self.settled_m is None:
            if self.still_steps >= FINGERS_SETTLED_STEPS:
                self.settled_m = width_m
        else:
            self.closed_further |= width_m < self.settled_m - PINCH_CLOSED_FURTHER_M
            self.lost |= width_m < self.settled_m - PINCH_LOST_M


class SwingDoor(OpeningMotion):
    """Open the door on its handle, up to ``until_rad``."""

    WHAT = "swing"

    def __init__(self, name, board, robot, cfg, until_rad: float, by_edge: bool = False):
        """``by_edge``: the hand holds the door's free edge (:class:`GoToEdge`, :class:`ReachEdge`),
        not its handle."""
        d = cfg.door
        super().__init__(name, board, robot, cfg, d.max_pull_steps, d.min_open_rad, d.stall_steps, d.stall_rad)
        self.until_rad, self.by_edge = until_rad, by_edge
        self.cracking = False  # a thin pinch that only cracks the door open for the edge grip
        self.theta0 = self.bearing0 = 0.0  # door angle and hand bearing about the hinge at the start
        self.q0 = self.R_WG_closed = None
        self.s_m = self.cmd_rad = 0.0
        self.pinched = False
        self.fingers = FingerWatch()
        self.speed_rad_s = self.lead_rad = 0.0
        self.squeeze = 1.0  # squeeze_factor where the pinch's fingers settled (the narrowest yet before that)
        self.hand_ahead_rad = 0.0  # the hand's angle less the door's, when the door was last read

    def start(self) -> None:
        e, d = self.episode, self.cfg.door
        X = self.X_WG()
        self.theta0 = e.progress or 0.0
        grasp = e.X_WG_grasp
        R_WG = grasp[1] if grasp else X[:3, :3]
        # A pinch (fingers stopped on the part, and no knob behind them) holds by friction only.
        width = self.read(FINGER_WIDTH)
        self.pinched = not self.by_edge and self.fingers_on_part(width)
        across = self.part_width_m()
        self.cracking = (self.pinched and d.edge_grip and across is not None and across < d.thin_pinch_m
                         and edge_grip_allowed(e, self.cfg, gap_angle(e.hinge, d.crack_gap_m)))
        self.fingers = FingerWatch()
        self.squeeze = 1.0
        lifted = d.lift_at_pinch_pace and e.hinge.at_top  # its weight on the grip, as on a pinch's friction
        self.speed_rad_s, self.lead_rad = pinch_pace(d, radius_from_hinge(X[:3, 3], e.hinge)) \
            if self.pinched or lifted else (d.pull_speed_rad_s, d.edge_lead_rad if self.by_edge else d.lead_rad)
        if self.cracking:
            self.lead_rad *= min(d.crack_speed_rad_s / self.speed_rad_s, 1.0)  # the same lead in time
            self.speed_rad_s = min(self.speed_rad_s, d.crack_speed_rad_s)
        self.bearing0 = bearing_about_hinge(X[:3, 3], e.hinge)
        self.hand_ahead_rad = 0.0
        self.q0, self.s_m, self.cmd_rad = self.held_target(), 0.0, self.theta0
        self.R_WG_closed = hinge_rotation(e.hinge, -self.theta0) @ R_WG

    def hand_angle(self) -> float:
        h = self.episode.hinge
        return self.theta0 + h.open_sign * turn_between(self.bearing0, bearing_about_hinge(self.X_WG()[:3, 3], h))

    def goal_reached(self) -> bool:
        p = self.progress()
        return p is not None and p >= self.until_rad

    def holding(self) -> bool:
        """On the edge: the fingers stopped on the panel (shut, it is out of them)."""
        return self.fingers_on_something() if self.by_edge else super().holding()

    def cracked(self) -> str | None:
        """A cracking pinch has the free edge ``crack_gap_m`` out: it hands the door over."""
        e = self.episode
        if not self.cracking or e.progress is None or edge_gap_m(e.hinge, e.progress) < self.cfg.door.crack_gap_m:
            return None
        return (f"a thin pinch ({self.fingers.settled_m * 1000 if self.fingers.settled_m else 0.0:.1f} mm) "
                f"cracked the door open to {e.progress:.2f} rad: the edge grip takes it")

    def handed_to_push(self) -> str | None:
        """With ``door.weak_pinch_to_push``: a pinch slowed by its squeeze below ``push_pace_rad_s``
        (what a push averages, its way round the edge included) lets go once the door is ajar for
        the push (pushing needs no grip)."""
        e, d = self.episode, self.cfg.door
        rate = self.pace()[0]
        if not (self.too_weak_to_swing(self.squeeze) and ajar_for_push(e, d)):
            return None
        return (f"a weak pinch ({self.read(FINGER_WIDTH) * 1000:.1f} mm, {self.squeeze:.0%} of the pace: {rate:.2f} "
                f"rad/s) opened the door to {e.progress or 0.0:.2f} rad: the push takes it")

    def too_weak_to_swing(self, squeeze: float) -> bool:
        """With ``door.weak_pinch_to_push``: a pinch whose ``squeeze`` slows it below what a push
        averages (``push_pace_rad_s``), to be handed to the push once the door is ajar."""
        d = self.cfg.door
        return (d.weak_pinch_to_push and self.pinched and squeeze < 1.0
                and self.speed_rad_s * squeeze < d.push_pace_rad_s)

    def failure(self) -> str | None:
        return self.cracked() or super().failure() or self.handed_to_push()

    def ahead_m(self) -> float:
        """How far (arc length at the door's width) the hand has gone round beyond the door."""
        e = self.episode
        hand = self.hand_angle()
        return (hand - (e.progress if e.progress is not None else hand)) * e.hinge.width_m

    def grip_lost(self) -> bool:
        """With ``door.limit_needs_grip``: the hand runs on, halfway to a slip, beyond a door that
        stopped, or a pinch's fingers closed ``PINCH_LOST_M`` past the part: the handle is out of
        its grip, the door is not at its limit (a pinched bar twisted out of the fingers at 0.7 of
        its range, and an edge pull's fingers closed 66 -> 12 mm at 0.77 of it, and the tree took
        both for open)."""
        d = self.cfg.door
        if self.by_edge:  # the rear finger gives way up to its limit (~3 cm of lead): only the fingers tell
            return d.limit_needs_grip and not self.holding()
        return d.limit_needs_grip and (self.ahead_m() > d.slip_m / 2 or (self.pinched and self.fingers.lost))

    def slipped(self) -> str | None:
        e = self.episode
        hand = self.hand_angle()
        ahead = self.ahead_m()
        if not self.holding() or ahead > self.cfg.door.slip_m:
            return f"handle slipped at {e.progress or 0.0:.2f} rad (hand {hand:.2f} rad)"
        wedged = self.forced_open()
        if wedged:
            return wedged
        # Fingers closing further alone do not tell a slip from a squeeze (a firm pinch on a
        # procedural bar closed 6.7 mm, real slips 6.0-6.4 mm): the hand must be on its way
        # ahead of the door too, halfway to the plain slip test (as the drawer's pull judges).
        # Closed far past the part with the door stopped: out of the fingers, however far the hand
        # has gone (a hand sliding off along the door's radius runs no farther round than it).
        gone = self.fingers.lost and e.stalled(self.cfg.door.stall_steps, self.cfg.door.stall_rad)
        if (self.cfg.door.finger_slip and self.pinched and self.fingers.closed_further
                and (ahead > self.cfg.door.slip_m / 2 or gone)):
            return (f"handle slipped out of the pinch at {e.progress or 0.0:.2f} rad (fingers "
                    f"{self.fingers.settled_m * 1000:.1f} -> {self.read(FINGER_WIDTH) * 1000:.1f} mm)")
        return None

    def forced_open(self) -> str | None:
        """A drop-front past ``wedge_min_rad`` whose handle forces the closed fingers
        ``wedge_open_m`` open past their narrowest: the bar is working in between them, on its way
        into the slot behind it, where it traps the hand (the arm cannot pitch the hand down with
        the panel). Let go now and the door's weight carries it on."""
        d, e = self.cfg.door, self.episode
        width, narrowest = self.read(FINGER_WIDTH), self.fingers.narrowest_m
        if (d.wedge_open_m <= 0 or self.by_edge or not e.hinge.at_bottom or (e.progress or 0.0) < d.wedge_min_rad
                or narrowest is None or width <= narrowest + d.wedge_open_m):
            return None
        return (f"the handle forced the closed fingers open at {e.progress or 0.0:.2f} rad "
                f"({narrowest * 1000:.1f} -> {width * 1000:.1f} mm): let go before it traps them")

    def observe(self) -> None:
        self.read_or_follow_door()
        width = self.read(FINGER_WIDTH)
        self.fingers.see(width)
        if self.pinched:  # where the fingers settled is the part's width (closing on past it: a slip)
            settled = self.fingers.settled_m
            self.squeeze = squeeze_factor(self.cfg.door, settled) if settled is not None else \
                min(self.squeeze, squeeze_factor(self.cfg.door, width))
        super().observe()

    def read_or_follow_door(self) -> None:
        """With ``door.unseen_from_hand``: a door not read this step is where the hand holding it
        says (a flap-up lifted past 1.45 rad left the cameras' view with the hand on it; its last
        reading, kept, read as a stall at its limit at 0.78 of its range)."""
        e = self.episode
        if e.progress is None:
            return
        hand = self.hand_angle()
        if e.read_now:
            self.hand_ahead_rad = hand - e.progress
        elif self.cfg.door.unseen_from_hand and self.holding():
            e.follow_hand(hand - self.hand_ahead_rad)

    def pace(self) -> tuple[float, float]:
        """(angle rate, lead) this step: a pinch's slowed by its squeeze (the same lead in time)."""
        return self.speed_rad_s * self.squeeze, self.lead_rad * self.squeeze

    def unreachable(self) -> str:
        return f"swing target unreachable at {self.episode.progress or 0.0:.2f} rad"


class _LedByIk:
    """Arc motions: the IK leads the hand each step, so with ``door.limit_needs_reach`` a stall is
    the door's limit only while the last solve reached its target."""

    def leading(self) -> bool:
        if not self.cfg.door.limit_needs_reach:
            return True
        result = self.read(IK_RESULT)
        return result is None or bool(result.success)


class SwingDoorArc(_LedByIk, SwingDoor):
    """The hand is led round the estimated hinge a little ahead of where the door is; each target
    is the hand's own position turned by a lead, so an error in the hinge estimate is not forced
    onto the handle. Up to ``door.arc_arm_only_rad`` the arm alone moves (until an arm-only solve
    fails)."""

    def start(self) -> None:
        super().start()
        # This swing still moves the arm alone (a crack: the base's jolt pulled thin pinches off).
        d = self.cfg.door
        self.weak_arm_only = d.weak_pinch_arm_only and self.weak_pinch()
        self.arm_only = d.arc_arm_only_rad > 0 or self.cracking or self.weak_arm_only
        self.arm_only_until = np.inf if self.cracking or self.weak_arm_only else d.arc_arm_only_rad
        self.asked_arm_only = False  # the last command was an arm-only one
        self.free_about = axis_along_hinge(self.R_WG_closed, self.episode.hinge)

    def weak_pinch(self) -> bool:
        """At the swing's start: :meth:`too_weak_to_swing`, the squeeze judged by the fingers'
        opening or the part's seen extent across them, the narrower (the fingers may still be
        closing as the swing starts)."""
        across = self.part_width_m()
        width = self.read(FINGER_WIDTH) if across is None else min(self.read(FINGER_WIDTH), across)
        return self.too_weak_to_swing(squeeze_factor(self.cfg.door, width))

    def command(self) -> MotionCommand:
        if self.cracking and self.fingers.settled_m is None:
            return self.hold_cmd(self.q0, "close")  # a thin part: pull only once the pads are on it
        h = self.episode.hinge
        theta = self.hand_angle()
        door = self.episode.progress if self.episode.progress is not None else theta
        speed, lead_rad = self.pace()
        # Lead from the hand and from the door: at the door's limit the hand must stop too, or
        # it stretches the grip until the handle slips out.
        self.cmd_rad = min(self.cmd_rad + speed * self.robot.dt_s, theta + lead_rad,
                           door + 2 * lead_rad, self.until_rad + lead_rad)
        # Never stand still behind the command: a hand sliding along a pinched plate reads as
        # ahead of the door, and a zero lead would stall a door that is still free to turn.
        lead = max(self.cmd_rad - theta, 0.5 * lead_rad if door < self.until_rad else 0.0)
        p_W = rotate_about_hinge(self.X_WG()[:3, 3], h, lead)
        R_WG = hinge_rotation(h, theta + (0.0 if self.pinched else lead)) @ self.R_WG_closed
        result = self.read(IK_RESULT)
        if self.asked_arm_only and result is not None and not result.success:
            self.arm_only = False  # out of the arm's reach: the whole body from now on
        self.asked_arm_only = self.arm_only and door < self.arm_only_until
        # A crack's or a weak pinch's lead is shorter than the swing's 2 cm tolerance: the arm would not move.
        tol = self.cfg.motion.grasp_pos_tol_m if self.cracking or (self.weak_arm_only and self.arm_only) else None
        return self.reach_cmd(p_W, R_WG, "close", loose=2.0, yaw=self.cfg.door.arc_yaw_free,
                              arm_only=self.asked_arm_only, free_about=self.free_about, pos_tol=tol)


class SwingDoorByBase(SwingDoor):
    """The seed's swing: the base drives diagonally back and away from the hinge side, the arm
    frozen at its joint target."""

    def command(self) -> MotionCommand:
        h, d = self.episode.hinge, self.cfg.door
        away = -np.sign(h.y_m) if h.y_m != 0 else 1.0  # away from the hinge's side
        direction = np.array([-np.cos(d.diagonal_rad), away * np.sin(d.diagonal_rad)])
        self.s_m += d.base_speed_m_s * self.robot.dt_s
        q = self.q0.copy()
        q[BASE_XY] += direction * self.s_m
        return self.hold_cmd(q, "close")


SWING_DOOR = {"arc": SwingDoorArc, "base": SwingDoorByBase}


# ====================================================================== door, from behind its free edge
class GoRoundEdge(CabinetMotion):
    """Go round the free edge of the ajar door (beside it, then beyond it). Starts the push plan
    (:attr:`CabinetEpisode.push`) the next two behaviours follow."""

    FINGERS = "close"

    def __init__(self, name, board, robot, cfg):
        super().__init__(name, board, robot, cfg, cfg.door.max_push_steps // 2)

    def start(self) -> None:
        e = self.episode
        geo = PushGeometry(e.hinge, e.handle_p, self.cfg.door)
        theta0 = e.progress or 0.0
        e.push = PushPlan(geo, theta0, geo.rotation(theta0, self.X_WG()[:3, :3]), [geo.side, geo.out])

    def goal(self) -> tuple[np.ndarray, np.ndarray]:
        plan = self.episode.push
        return plan.geometry.at(plan.waypoints[plan.waypoint], plan.theta0_rad), plan.R_WG

    def done(self) -> bool:
        plan = self.episode.push
        return plan.waypoint == len(plan.waypoints) - 1 and self.reached(*self.goal(), scale=2.0)

    def command(self) -> MotionCommand:
        plan = self.episode.push
        p_W, R_WG = self.goal()
        if self.reached(p_W, R_WG, scale=2.0) and plan.waypoint < len(plan.waypoints) - 1:
            plan.waypoint += 1
            p_W, R_WG = self.goal()
        return self.reach_cmd(*self.step_toward(plan.carrot, p_W, R_WG), self.FINGERS)


class ReachBehindDoor(CabinetMotion):
    """From beyond the edge to the contact point behind the door's back face."""

    def __init__(self, name, board, robot, cfg):
        super().__init__(name, board, robot, cfg, cfg.door.max_push_steps // 3)

    def goal(self) -> tuple[np.ndarray, np.ndarray]:
        plan = self.episode.push
        return plan.geometry.at(plan.geometry.contact, plan.theta0_rad), plan.R_WG

    def done(self) -> bool:
        return self.reached(*self.goal(), scale=2.0)

    def command(self) -> MotionCommand:
        return self.reach_cmd(*self.step_toward(self.episode.push.carrot, *self.goal()), "close")


# ====================================================================== door, by its free edge
class GoToEdge(GoRoundEdge):
    """Plan an edge grip (:class:`EdgeGripGeometry`, on :attr:`CabinetEpisode.push`) at the door's
    angle now and go there as :class:`GoRoundEdge` goes round the edge, fingers open: in front of
    the door beyond its free edge, then beside the edge in the panel's plane, the hand turning to
    point along the panel. (A joint-space move to the pre-grasp, as a handle's, knocked the door
    shut; the arm alone from where the crack left the base could not reach beside the edge.)"""

    FINGERS = "open"

    def start(self) -> None:
        e = self.episode
        geo = EdgeGripGeometry(e.hinge, e.handle_p, self.cfg.door, self.cfg.door.edge_pregrasp_m)
        theta0 = e.progress or 0.0
        e.push = PushPlan(geo, theta0, geo.rotation(theta0, self.X_WG()[:3, :3]), [geo.side, geo.out])
        e.edge_grips += 1
        e.X_WG_grasp = (geo.at(geo.contact, theta0), e.push.R_WG.copy())

    def done(self) -> bool:
        plan = self.episode.push
        # Settled too: a base still coasting strays the hand across the panel on the reach in.
        return (plan.waypoint == len(plan.waypoints) - 1 and self.reached(*self.goal())
                and self.read(TCP_SPEED) <= self.cfg.motion.settled_speed_m_s)


class ReachEdge(CabinetMotion):
    """From beside the free edge along the panel to the edge grip, the open fingers either side
    of the panel, at a grasp's pace and to its tolerance."""

    def __init__(self, name, board, robot, cfg):
        super().__init__(name, board, robot, cfg, cfg.door.max_push_steps // 3)
        self.ramp = ApproachRamp(cfg.motion.approach_speed_m_s * robot.dt_s, cfg.door.edge_pregrasp_m)

    def start(self) -> None:
        self.ramp.reset()

    def done(self) -> bool:
        p_W, R_WG = self.episode.X_WG_grasp
        return self.ramp.issued and self.reached(p_W, R_WG, pos_m=2 * self.cfg.motion.grasp_pos_tol_m)

    def command(self) -> MotionCommand:
        p_W, R_WG = self.episode.X_WG_grasp
        waypoint = self.ramp.next(p_W, R_WG)
        return self.reach_cmd(waypoint, R_WG, "open", pos_tol=self.cfg.motion.grasp_pos_tol_m)


class CloseOnEdge(CloseGripper):
    """Close the fingers on the door's edge; failed when they shut on nothing (the edge missed)."""

    def holding(self) -> bool:
        return self.fingers_on_something()


class PushDoor(OpeningMotion):
    """Push the door's back face open, up to ``goal_rad``. A push that stalls early is no
    failure of its own: the budget ends it."""

    STUCK_FAILS = False
    WHAT = "push"

    def __init__(self, name, board, robot, cfg):
        d = cfg.door
        super().__init__(name, board, robot, cfg, d.max_push_steps, d.min_open_rad, d.stall_steps, d.stall_rad)
        self.cmd_rad = 0.0
        self.q0 = self.p_W_base = None  # joint target and base xy when the push started

    def start(self) -> None:
        self.cmd_rad = self.episode.progress or self.episode.push.theta0_rad
        self.q0 = self.held_target()
        self.p_W_base = self.held_target()[BASE_XY].copy()

    def door_angle(self) -> float:
        return self.episode.progress if self.episode.progress is not None else self.cmd_rad

    def goal_reached(self) -> bool:
        p = self.progress()
        return p is not None and p >= self.cfg.door.goal_rad

    def unreachable(self) -> str:
        return f"push target unreachable at {self.episode.progress or 0.0:.2f} rad"


def push_lead_rad(d: DoorParams, radius_m: float) -> float:
    """The arc push's lead: ``push_lead_rad``, or more, so that it is ``push_lead_m`` long at the
    contact ``radius_m`` from the hinge."""
    return max(d.push_lead_rad, d.push_lead_m / max(radius_m, 1e-3))


class PushDoorArc(_LedByIk, PushDoor):
    """The hand follows the contact point's arc a lead ahead of the door."""

    def command(self) -> MotionCommand:
        d, geo = self.cfg.door, self.episode.push.geometry
        theta = self.door_angle()
        lead = push_lead_rad(d, radius_from_hinge(geo.contact, geo.hinge))
        self.cmd_rad = min(self.cmd_rad + d.push_speed_rad_s * self.robot.dt_s, theta + lead, d.goal_rad + lead)
        a = self.cmd_rad
        return self.reach_cmd(geo.at(geo.contact, a), geo.rotation(a, self.X_WG()[:3, :3]), "close", loose=2.0)


class PushDoorByBase(PushDoor):
    """The seed's pry: the base drives along the arc's tangent, the arm frozen; lead-limited like
    the arc (the base stops when the door stops following it)."""

    def command(self) -> MotionCommand:
        d, plan = self.cfg.door, self.episode.push
        theta = self.door_angle()
        step = d.base_speed_m_s * self.robot.dt_s
        travelled = float(np.linalg.norm(self.p_W_base - self.q0[BASE_XY]))
        allowed = (theta - plan.theta0_rad + d.push_lead_rad) * plan.geometry.hinge.width_m
        if travelled < allowed:
            self.p_W_base = self.p_W_base + plan.geometry.tangent(theta) * step
        q = self.q0.copy()
        q[BASE_XY] = self.p_W_base
        return self.hold_cmd(q, "close")


PUSH_DOOR = {"arc": PushDoorArc, "base": PushDoorByBase}


# ====================================================================== conditions
class DoorCondition(CabinetBehaviour, ConditionBehaviour):
    """A condition on the door, judged with the policy's config."""

    def __init__(self, name, board, cfg):
        self.cfg = cfg
        super().__init__(name, board)


class DoorAjar(DoorCondition):
    """Open far enough for the hand to fit between the door and the cabinet front."""

    def holds(self) -> bool:
        return ajar_for_push(self.episode, self.cfg.door)


def ajar_for_push(e, d: DoorParams) -> bool:
    """The door stands at ``push_min_rad`` or its free edge ``push_min_gap_m`` out of the closed front."""
    angle = e.progress or 0.0
    if angle >= d.push_min_rad:
        return True
    return d.push_min_gap_m > 0 and e.hinge is not None and edge_gap_m(e.hinge, angle) >= d.push_min_gap_m


EDGE_GRIPS_PER_EPISODE = 2  # an edge grip that failed twice will not hold this door


def edge_grip_allowed(e, cfg, angle: float) -> bool:
    """An edge grip may be tried at door ``angle``: on in the config, tried fewer than
    ``EDGE_GRIPS_PER_EPISODE`` times, and the hand fits there: no more than the hand-fits test's
    ``max_points`` of the geometry seen round the handle (a neighbouring door, a frame beyond the
    free edge) inside the hand, beyond the edge or at the grasp."""
    d, c = cfg.door, cfg.grasp.clearance
    if not d.edge_grip or e.hinge is None or e.handle_p is None or e.edge_grips >= EDGE_GRIPS_PER_EPISODE:
        return False
    geo = EdgeGripGeometry(e.hinge, e.handle_p, d, d.edge_pregrasp_m)
    R = hinge_rotation(e.hinge, angle) @ geo.R_WG_closed  # the hand's boxes are symmetric under its roll
    pts = e.obstacles.points
    return all(points_in_hand(pts, geo.at(p, angle), R, OPEN_FINGER_WIDTH_M, c.margin_m) <= c.max_points
               for p in (geo.out, geo.contact))


class DoorCracked(DoorCondition):
    """Ajar enough for an edge grip (``edge_min_gap_m``), less than ``edge_max_rad``, and the hand fits."""

    def holds(self) -> bool:
        e, d = self.episode, self.cfg.door
        angle = e.progress or 0.0
        return (e.hinge is not None and angle < d.edge_max_rad and edge_gap_m(e.hinge, angle) >= d.edge_min_gap_m
                and edge_grip_allowed(e, self.cfg, angle))


class HoldsLiftedDoor(DoorCondition):
    """With ``door.hold_lifted``: the hand holds a door hinged at its top edge (let go, it falls shut)."""

    def holds(self) -> bool:
        e = self.episode
        return bool(self.cfg.door.hold_lifted and e.touched and e.hinge is not None and e.hinge.at_top)


class DoorOpen(DoorCondition):
    """At its goal angle, or stopped at its limit while being led."""

    def holds(self) -> bool:
        e = self.episode
        return e.at_limit or (e.progress or 0.0) >= self.cfg.door.goal_rad
