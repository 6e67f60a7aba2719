"""The door swing's pace and slip checks on a hand-built episode (no simulator): how fast a
pinch turns a narrow or a wide door, a pinch that slides out of the fingers, the arm-only start
of the swing, the stall that is no limit while the IK fails, and fingers stuck on a front."""
import numpy as np
import pytest

from az_manipulator.behavior import FeatureBoard
from az_manipulator.policies.cabinet import opening as O
from az_manipulator.policies.cabinet import perception as P
from az_manipulator.planning.ik import IKResult
from az_manipulator.policies.cabinet.behaviours import FINGER_WIDTH, IK_RESULT, Q, TCP, CloseGripper, HoldStill
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.episode import EPISODE_KEY, CabinetEpisode, GraspChoice
from az_manipulator.policies.cabinet.tree import finish_steps
from az_manipulator.robot_geometry import HAND_BOX_TCP
from az_manipulator.policies.cabinet.opening_behaviours import (DoorAjar, FingerWatch, HoldsLiftedDoor, SwingDoorArc,
                                                                pinch_pace, push_lead_rad)
from py_trees.common import Status

DOOR = "OpenCabinetDoor"


def door_cfg(variant="default", **door):
    cfg = CabinetPolicyConfig.load(DOOR, variant)
    for k, v in door.items():
        setattr(cfg.door, k, v)
    return cfg


@pytest.mark.parametrize("radius,expected", [(0.22, 0.8), (0.30, 0.6), (0.55, 0.4), (0.70, 0.455), (0.77, 0.5005),
                                             (1.5, 0.8)])
def test_a_pinch_turns_narrow_and_wide_doors_faster_never_slower(radius, expected):
    d = door_cfg(pinch_pace="handle", pinch_speed_m_s=0.18, pinch_wide_rate_per_m=0.65).door
    rate, lead = pinch_pace(d, radius)
    # 0.18 m/s at the handle or 0.65 rad/s per metre of radius, within [0.4, 0.8] rad/s
    assert rate == pytest.approx(expected)
    assert lead / rate == pytest.approx(d.pinch_lead_rad / d.pinch_speed_rad_s)  # the same lead in time


def test_the_angular_pace_is_the_pinch_speed_whatever_the_door():
    d = door_cfg(pinch_pace="angular").door
    assert pinch_pace(d, 0.22) == pinch_pace(d, 0.7) == (d.pinch_speed_rad_s, d.pinch_lead_rad)


def test_finger_watch_waits_for_the_fingers_to_settle_then_sees_them_close_further():
    w = FingerWatch()
    for width in (0.054, 0.040, 0.025, 0.018, 0.0179, 0.0179, 0.0179):  # still closing, then on the part
        w.see(width)
    assert w.settled_m == pytest.approx(0.0179) and not w.closed_further
    w.see(0.0160)  # 2 mm: the part squeezed, not lost
    assert not w.closed_further
    w.see(0.0119)
    assert w.closed_further


class FakeRobot:
    dt_s = 0.05
    kinematics = None

    def held_target(self, q):
        return q.copy()


def swing_on_board(cfg, width_m):
    """A SwingOpen on a closed left-hinged door (hinge at y = 0.3, 0.55 m wide), the hand pinching
    a vertical bar near the free edge."""
    board = FeatureBoard()
    e = CabinetEpisode(cfg, "door")
    e.hinge = O.Hinge(-0.25, 0.3, -1.0, 0.55)
    e.handle = P.HandleEstimate(np.array([-0.29, -0.2, 0.3]), -0.3, -0.25, 0.02, 0.2, 50, True)
    e.progress = 0.0
    X = np.eye(4)
    X[:3, 3] = [-0.29, -0.2, 0.3]
    board.update(**{EPISODE_KEY: e, Q: np.zeros(13), TCP: X, FINGER_WIDTH: width_m, "tcp_speed": 0.0})
    swing = SwingDoorArc("SwingOpen", board, FakeRobot(), cfg, cfg.door.goal_rad)
    swing.command = lambda: None  # the test checks the verdicts, not the IK targets
    swing.initialise()
    return board, swing


@pytest.mark.parametrize("finger_slip", [True, False])
def test_a_pinch_sliding_out_of_the_fingers_fails_the_swing_once_the_hand_leads(finger_slip):
    board, swing = swing_on_board(door_cfg(finger_slip=finger_slip), 0.054)
    assert swing.pinched
    for width in (0.040, 0.018, 0.018, 0.018, 0.018):  # the fingers settle on the bar
        board.set(FINGER_WIDTH, width)
        swing.observe()
        assert swing.slipped() is None
    board.set(FINGER_WIDTH, 0.011)  # ... and close past it, the hand not yet ahead of the door:
    swing.observe()  # a squeeze, not yet a slip
    assert swing.slipped() is None
    d = swing.cfg.door
    swing.hand_angle = lambda: 0.6 * d.slip_m / swing.episode.hinge.width_m  # the hand 0.6 slip_m ahead
    if not finger_slip:
        assert swing.slipped() is None
        return
    assert swing.update() == Status.FAILURE
    assert "slipped out of the pinch at 0.00 rad (fingers 18.0 -> 11.0 mm)" in swing.feedback_message


DROP_FRONT = O.Hinge(-0.25, 0.0, -1.0, 0.45, axis="y", z_m=0.25)
FLAP_UP = O.Hinge(-0.25, 0.0, 1.0, 0.40, axis="y", z_m=0.7)


@pytest.mark.parametrize("lift_at_pinch_pace,hinge,pinch_paced", [
    (True, FLAP_UP, True), (False, FLAP_UP, False), (True, DROP_FRONT, False), (True, None, False)])
def test_a_flap_up_is_lifted_at_a_pinch_pace_however_it_is_held(lift_at_pinch_pace, hinge, pinch_paced):
    """A knob (the fingers shut round its post: no pinch) lifting a flap-up at the full pace and
    lead slid out of the fingers at 1.1-1.8 rad, the door's weight and damping on it; lifted at a
    pinch's pace and lead it held. Side doors and drop-fronts keep the full pace."""
    cfg = door_cfg(lift_at_pinch_pace=lift_at_pinch_pace)
    board, swing = swing_on_board(cfg, 0.0)  # shut: behind a knob's head, not a pinch
    if hinge is not None:
        swing.episode.hinge = hinge
        swing.initialise()
    assert swing.episode.hinge.at_top == (hinge is FLAP_UP) and not swing.pinched
    radius = O.radius_from_hinge(swing.X_WG()[:3, 3], swing.episode.hinge)
    expected = pinch_pace(cfg.door, radius) if pinch_paced else (cfg.door.pull_speed_rad_s, cfg.door.lead_rad)
    assert (swing.speed_rad_s, swing.lead_rad) == pytest.approx(expected)
    assert (swing.lead_rad < cfg.door.lead_rad) == pinch_paced


class LeadingRobot(FakeRobot):
    """Its last joint target ran ahead of where it is (a swing leading a door into its stop)."""

    def held_target(self, q):
        return q + 0.05


@pytest.mark.parametrize("hold_lifted,hinge,touched,holds", [
    (True, FLAP_UP, True, True), (False, FLAP_UP, True, False), (True, DROP_FRONT, True, False),
    (True, FLAP_UP, False, False)])
def test_a_flap_up_held_open_is_held_up_where_the_robot_stands(hold_lifted, hinge, touched, holds):
    """Let go, a flap-up falls shut (the success needs it static at 0.9 of its range): the tree
    keeps holding a top-hinged door it opened, at the joints where they are; the last target, led
    ahead of the door into its stop, would pull the knob out of the fingers."""
    cfg = door_cfg(hold_lifted=hold_lifted)
    board, swing = swing_on_board(cfg, 0.0)
    e = swing.episode
    e.hinge, e.touched = hinge, touched
    cond = HoldsLiftedDoor("HoldsLiftedDoor", board, cfg)
    cond.initialise()
    assert (cond.update() == Status.SUCCESS) == holds
    q = np.linspace(0.0, 1.2, 13)
    board.set(Q, q)
    there = HoldStill("HoldLifted", board, LeadingRobot(), cfg, fingers="close", where_it_is=True)
    there.initialise()
    assert np.allclose(there.q_hold, q)
    sent = HoldStill("HoldStill", board, LeadingRobot(), cfg)
    sent.initialise()
    assert np.allclose(sent.q_hold, q + 0.05)


@pytest.mark.parametrize("task,variant,releases,where_it_is", [(DOOR, "default", False, True),
                                                               (DOOR, "paper", False, False),
                                                               ("OpenCabinetDrawer", "default", True, None)])
def test_the_default_door_tree_keeps_hold_of_the_open_door_where_the_hand_is(task, variant, releases, where_it_is):
    """Default doors: no let-go at the end, the joints held where they are (a door let go after a
    swing past its goal rebounded and stood still too late; a flap-up let go falls shut; a target
    led ahead would push on). The paper's tree holds where the joints were last sent; drawers let go."""
    cfg = CabinetPolicyConfig.load(task, variant)
    nodes = [n for b in finish_steps(FeatureBoard(), FakeRobot(), cfg) for n in b.iterate()]
    names = [n.name for n in nodes]
    assert ("OpenFingersAfterOpen" in names) == releases
    if not releases:
        (hold,) = [n for n in nodes if n.name == "HoldOpen"]
        assert isinstance(hold, HoldStill) and hold.fingers == "close" and hold.where_it_is == where_it_is


@pytest.mark.parametrize("variant,has_hold", [("default", True), ("paper", False)])
def test_a_door_tree_that_lets_go_at_the_end_still_holds_a_lifted_door(variant, has_hold):
    cfg = CabinetPolicyConfig.load(DOOR, variant)
    cfg.tree.release_at_end = True
    names = [n.name for b in finish_steps(FeatureBoard(), FakeRobot(), cfg) for n in b.iterate()]
    assert ("HoldsLiftedDoor" in names) == has_hold
    assert "HoldStill" in names


@pytest.mark.parametrize("wedge_open_m,bottom,fires", [(0.01, True, True), (0.0, True, False), (0.01, False, False)])
def test_closed_fingers_forced_open_on_a_drop_front_let_go_before_it_traps_them(wedge_open_m, bottom, fires):
    """A drop-front's bar worked in between the closed fingers from 0.8 rad on (0 -> 29 mm) and
    slid into the slot behind it: the hand, trapped, held the door at 0.88 of its range to the
    end. Forced 1 cm open past their narrowest with the door past 45 deg, the swing fails while the
    hand can still let go (the door's weight carries it on; let go at 0.34 rad, a damped one crept).
    A side door's fingers forced open are no trap."""
    assert DROP_FRONT.at_bottom and not FLAP_UP.at_bottom
    board, swing = swing_on_board(door_cfg(wedge_open_m=wedge_open_m), 0.054)
    if bottom:
        swing.episode.hinge = DROP_FRONT
    assert swing.episode.hinge.at_bottom == bottom
    swing.episode.progress = swing.cfg.door.wedge_min_rad - 0.01  # not yet past 45 deg: let ride
    for width in (0.030, 0.002, 0.002, 0.0125):
        board.set(FINGER_WIDTH, width)
        swing.observe()
        assert swing.slipped() is None
    swing.fingers = FingerWatch()  # a fresh swing's watch
    swing.episode.progress = swing.cfg.door.wedge_min_rad
    for width in (0.030, 0.008, 0.002, 0.002, 0.002, 0.011):  # closed round the bar; 9 mm open: a squeeze
        board.set(FINGER_WIDTH, width)
        swing.observe()
        assert swing.slipped() is None
    assert swing.fingers.narrowest_m == pytest.approx(0.002)
    board.set(FINGER_WIDTH, 0.0125)
    swing.observe()
    if not fires:
        assert swing.slipped() is None
        return
    assert swing.update() == Status.FAILURE
    assert f"forced the closed fingers open at {swing.cfg.door.wedge_min_rad:.2f} rad (2.0 -> 12.5 mm)" in swing.feedback_message


def test_fingers_closed_far_past_the_part_with_the_door_stopped_are_a_slip_not_the_limit():
    """An edge pull's fingers closed 66 -> 12 mm as the door stopped at 0.77 of its range; the hand,
    sliding off along the door's radius, ran no farther round than the door, and the stall read as
    the limit (HoldStill below the threshold). Closed 15 mm past the part, the stall is a slip."""
    cfg = door_cfg()
    board, swing = swing_on_board(cfg, 0.070)
    d, e = cfg.door, swing.episode
    for width in (0.066, 0.066, 0.066, 0.066):
        board.set(FINGER_WIDTH, width)
        swing.observe()
    board.set(IK_RESULT, ik(True))
    stopped = d.min_open_rad + 0.3
    e.progress = stopped
    e.stalled = lambda steps, eps: True
    swing.steps = d.stall_steps + 2
    swing.hand_angle = lambda: stopped  # the hand no farther round than the door
    board.set(FINGER_WIDTH, 0.059)  # 7 mm: a squeeze at the limit
    swing.observe()
    assert swing.limit_reached() and swing.slipped() is None
    board2, swing2 = swing_on_board(cfg, 0.070)
    for width in (0.066, 0.066, 0.066, 0.066, 0.040, 0.012):  # settled, then closed 54 mm past it
        board2.set(FINGER_WIDTH, width)
        swing2.observe()
    board2.set(IK_RESULT, ik(True))
    swing2.episode.progress = stopped
    swing2.episode.stalled = lambda steps, eps: True
    swing2.steps = d.stall_steps + 2
    swing2.hand_angle = lambda: stopped
    assert not swing2.limit_reached()
    assert swing2.update() == Status.FAILURE
    assert "slipped out of the pinch" in swing2.feedback_message and "66.0 -> 12.0 mm" in swing2.feedback_message


def test_paper_keeps_the_door_as_it_was_measured():
    d, m = door_cfg("paper").door, CabinetPolicyConfig.load(DOOR, "paper").motion
    assert (d.pinch_pace, d.finger_slip, d.push_out_m, d.wedge_open_m) == ("angular", False, 0.10, 0.0)
    assert not d.lift_at_pinch_pace and not d.hold_lifted and not d.unseen_from_hand
    assert (m.cartesian_speed_m_s, m.cartesian_turn_rad_s) == (0.3, 1.5)


def ik(success: bool) -> IKResult:
    return IKResult(success, np.zeros(13), None if success else "infeasible", 0.001)


def test_the_arm_alone_starts_the_swing_until_its_ik_fails_or_the_door_is_past_the_angle():
    cfg = door_cfg(arc_arm_only_rad=0.2)  # off in default (see its config)
    board, swing = swing_on_board(cfg, 0.054)
    asked = []
    swing.reach_cmd = lambda *a, **kw: asked.append(kw["arm_only"])
    del swing.command  # the real command, with reach_cmd recorded
    swing.command()
    board.set(IK_RESULT, ik(True))
    swing.command()
    board.set(IK_RESULT, ik(False))  # out of the arm's reach
    swing.command()
    board.set(IK_RESULT, ik(True))
    swing.command()
    assert asked == [True, True, False, False]
    board2, late = swing_on_board(cfg, 0.054)
    late.episode.progress = cfg.door.arc_arm_only_rad + 0.01
    late.reach_cmd = lambda *a, **kw: asked.append(kw["arm_only"])
    del late.command
    late.command()
    assert asked[-1] is False
    assert door_cfg("paper").door.arc_arm_only_rad == 0.0
    board3, off = swing_on_board(door_cfg(), 0.054)  # default: the whole body from the start
    off.reach_cmd = lambda *a, **kw: asked.append(kw["arm_only"])
    del off.command
    off.command()
    assert asked[-1] is False


@pytest.mark.parametrize("needs_reach", [True, False])
def test_a_stall_while_the_ik_fails_is_no_limit(needs_reach):
    board, swing = swing_on_board(door_cfg(limit_needs_reach=needs_reach), 0.054)
    board.set(IK_RESULT, ik(True))
    assert swing.leading()
    board.set(IK_RESULT, ik(False))
    assert swing.leading() is (not needs_reach)


@pytest.mark.parametrize("needs_grip", [True, False])
def test_a_stall_while_the_hand_runs_on_beyond_the_door_is_no_limit(needs_grip):
    """The door stopped past min_open_rad: its limit while the hand stays with it; with the hand
    halfway to a slip ahead of it (the handle going out of the grip), not (unless turned off)."""
    cfg = door_cfg(limit_needs_grip=needs_grip)
    board, swing = swing_on_board(cfg, 0.054)
    d, e = cfg.door, swing.episode
    board.set(IK_RESULT, ik(True))
    stopped = d.min_open_rad + 0.1
    e.progress = stopped
    e.stalled = lambda steps, eps: True  # no growth over the stall window
    swing.steps = d.stall_steps + 2
    swing.hand_angle = lambda: stopped + 0.2 * d.slip_m / e.hinge.width_m  # the hand with the door
    assert swing.limit_reached()
    swing.hand_angle = lambda: stopped + 0.6 * d.slip_m / e.hinge.width_m  # running on beyond it
    assert swing.limit_reached() is (not needs_grip)
    assert door_cfg("paper").door.limit_needs_grip is False and door_cfg().door.limit_needs_grip is True


class FakeKinematics:
    @staticmethod
    def joint_mask(**_):
        return np.ones(13, bool)


def close_on_board(cfg):
    board = FeatureBoard()
    e = CabinetEpisode(cfg, "door")
    X = np.eye(4)
    X[:3, :3] = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]  # approach (TCP z) along +x, into the front
    X[:3, 3] = [-0.3, 0.0, 0.46]
    board.update(**{EPISODE_KEY: e, Q: np.zeros(13), TCP: X, FINGER_WIDTH: 0.078, "tcp_speed": 0.0})
    robot = FakeRobot()
    robot.kinematics = FakeKinematics()
    close = CloseGripper("CloseGripper", board, robot, cfg)
    close.initialise()
    return board, close


def test_fingers_stuck_on_the_front_back_the_hand_off_until_they_close():
    cfg = door_cfg()
    m = cfg.motion
    board, close = close_on_board(cfg)
    targets = []
    for step in range(5):  # the fingers do not move
        close.steps = step
        cmd = close.command()
        targets.append(cmd.gripper_targets[0].position[0] if cmd.gripper_targets else None)
    assert targets[:2] == [None, None]  # closing where the grasp put the hand
    assert targets[2:] == pytest.approx([-0.3 - k * m.unjam_step_m for k in (1, 2, 3)])  # backing off along the approach
    close.steps = m.close_steps
    close.still = True
    assert not close.done()  # still stuck, and not yet backed off unjam_m
    board.set(FINGER_WIDTH, 0.030)  # they close on the bar
    assert close.done() and not close.command().gripper_targets  # done; the hand goes back to the grasp pose
    cfg_paper = CabinetPolicyConfig.load(DOOR, "paper")
    assert cfg_paper.motion.unjam_m == 0.0


def test_a_hand_on_a_bar_along_a_horizontal_hinge_may_turn_about_the_bar():
    from az_manipulator.policies.cabinet.opening_behaviours import axis_along_hinge
    flap = O.Hinge(-0.25, 0.0, -1.0, 0.4, axis="y", z_m=0.3)
    # TCP +z along +x (into the door), fingers closing vertically: TCP x runs along the bar (world y)
    bar_grasp = P.grasp_rotation(np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), None)
    np.testing.assert_allclose(np.abs(axis_along_hinge(bar_grasp, flap)), [1.0, 0, 0])
    # fingers closing along the hinge (a knob closed sideways): the closing axis is the free one
    knob_grasp = P.grasp_rotation(np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), None)
    np.testing.assert_allclose(np.abs(axis_along_hinge(knob_grasp, flap)), [0, 1.0, 0])
    assert axis_along_hinge(bar_grasp, O.Hinge(-0.25, 0.3, -1.0, 0.55)) is None  # side hinge: turns with the door
    tilted = P.grasp_rotation(np.array([1.0, 0, 0]), np.array([0, np.sin(0.6), np.cos(0.6)]), None)
    assert axis_along_hinge(tilted, flap) is None  # no TCP axis within 0.3 rad of the hinge


def test_a_door_angle_that_jumps_in_one_step_is_a_misreading():
    """A flap's panel seen edge-on read 0.69 -> 2.34 -> 0.83 rad: the jump is skipped, the last
    angle kept (a stall test reading it would have stopped a door that was still turning)."""
    cfg = door_cfg()
    e = CabinetEpisode(cfg, "door")
    e.hinge = O.Hinge(-0.02, 0.4, -1.0, 0.5)
    rng = np.random.default_rng(2)

    def panel(angle):
        s = rng.uniform(0, 0.5, 800)
        z = rng.uniform(0.3, 0.9, 800)
        return np.array([-0.02, 0.4, 0.0]) + np.outer(s, [-np.sin(angle), -np.cos(angle), 0]) + np.outer(z, [0, 0, 1])

    e.closed_direction = O.panel_direction(panel(0.0), e.hinge, 0.125)
    e._update_progress(panel(0.69))
    assert e.progress == pytest.approx(0.69, abs=0.02)
    e._update_progress(panel(0.69 + cfg.door.max_step_rad + 0.2))
    assert e.progress == pytest.approx(0.69, abs=0.02)  # kept
    e._update_progress(panel(0.83))
    assert e.progress == pytest.approx(0.83, abs=0.02)
    # a door that really jumps (a flap falling open): the second reading in a row is taken
    e._update_progress(panel(1.3))
    assert e.progress == pytest.approx(0.83, abs=0.02)
    e._update_progress(panel(1.7))
    assert e.progress == pytest.approx(1.7, abs=0.02)


@pytest.mark.parametrize("width", [0.7, 0.4, 0.245, 0.15])
def test_the_push_presses_with_the_whole_hand_on_the_back_face_and_not_too_near_the_hinge(width):
    """The contact lies ``push_inset_m`` in from the free edge, so that the hand behind the TCP
    (``HAND_BOX_TCP``, 13 cm along the approach) stays on the back face; a narrow door is pushed
    no nearer its hinge than ``push_min_radius_fraction`` of its width. The paper variant keeps
    the 6 cm inset it was measured with."""
    d = door_cfg().door
    hand_behind_tcp = -HAND_BOX_TCP[0][2]
    assert d.push_inset_m >= hand_behind_tcp - 0.01 - 1e-9  # at most 1 cm of the hand past the free edge
    assert 0.5 <= d.push_min_radius_fraction < 1.0
    h = O.Hinge(-0.25, 0.4, -1.0, width)
    geo = O.PushGeometry(h, np.array([-0.3, 0.4 - width + 0.05, 0.5]), d)
    r = (geo.contact[1] - h.y_m) / h.open_sign  # along the closed panel, from the hinge
    f = d.push_min_radius_fraction
    assert r == pytest.approx(max(width - d.push_inset_m, f * width))
    if width >= d.push_inset_m / (1.0 - f):
        assert width - r == pytest.approx(d.push_inset_m)  # a wide door: the inset
    else:
        assert r == pytest.approx(f * width) and width - r < d.push_inset_m  # a narrow one
    paper = door_cfg("paper").door
    assert (paper.push_inset_m, paper.push_min_radius_fraction) == (0.06, 0.0)


@pytest.mark.parametrize("bottom", [True, False])
def test_a_flap_is_pushed_behind_its_free_edge_across_from_its_handle(bottom):
    """A drop-front (bottom hinge) or flap-up (top hinge): the push goes beyond the free edge
    (above or below it) and to the back face there, at the handle's y, and turns with the door."""
    d = door_cfg().door
    h = O.Hinge(-0.25, 0.0, -1.0 if bottom else 1.0, 0.4, axis="y", z_m=0.3 if bottom else 0.9)
    handle = np.array([-0.3, 0.05, 0.66 if bottom else 0.54])
    geo = O.PushGeometry(h, handle, d)
    free_z = 0.7 if bottom else 0.5
    beyond = 1.0 if bottom else -1.0  # above a drop-front's free edge, below a flap-up's
    assert geo.side[1] == geo.out[1] == geo.contact[1] == pytest.approx(0.05)
    assert (geo.side[2] - free_z) * beyond == pytest.approx(d.push_out_m)
    assert geo.side[0] < h.x_m - d.panel_thickness_m < h.x_m < geo.contact[0]  # in front, then behind
    assert (free_z - geo.contact[2]) * beyond == pytest.approx(d.push_inset_m)
    np.testing.assert_allclose(geo.R_WG_closed[:, 2], [0, 0, -beyond])  # pointing along the panel to the hinge
    for angle in (0.5, 1.2):
        p = geo.at(geo.contact, angle)
        assert O.radius_from_hinge(p, h) == pytest.approx(O.radius_from_hinge(geo.contact, h))
        R = geo.rotation(angle, np.eye(3))
        np.testing.assert_allclose(R[:, 2], O.hinge_rotation(h, angle) @ geo.R_WG_closed[:, 2], atol=1e-12)


def test_an_attempt_keeps_to_the_antipodal_grasp_it_chose_while_the_cloud_re_ranks():
    """Antipodal pairs re-rank as the merged cloud grows; followed by rank, the pre-grasp chased a
    new pair nearly every step (7119: budget exhausted). With sticky_m the attempt follows the
    candidate nearest its choice, its hand orientation kept; a fallback choice (too few points)
    gives way to the sampler's own grasps; by rank without sticky_m."""
    cfg = door_cfg()
    cfg.grasp.sampler = "antipodal"
    e = CabinetEpisode(cfg, "door")
    y, z = np.array([0, 1.0, 0]), np.array([0, 0, 1.0])
    x = np.array([1.0, 0, 0])
    a = P.GraspCandidate(np.array([-0.29, -0.21, 0.21]), y, x, 0.1, "antipodal w13mm")
    e.grasps = [a]
    p, R, _ = e.choose_grasp(0, np.eye(3))
    np.testing.assert_allclose(p, a.position)
    a2 = P.GraspCandidate(a.position + [0, -0.008, 0], P.grasp_rotation(x, y + 0.2 * z, None)[:, 1], x, 0.2, "antipodal w16mm")
    b = P.GraspCandidate(a.position + [0, -0.05, 0], y, x, 0.05, "antipodal w18mm")
    e.grasps = [b, a2]
    p2, R2, approach = e.choose_grasp(0, np.eye(3))
    np.testing.assert_allclose(p2, a2.position)
    np.testing.assert_allclose(R2, R)
    np.testing.assert_allclose(approach, R[:, 2])
    cfg.grasp.antipodal.sticky_m = None
    p3, _, _ = e.choose_grasp(0, np.eye(3))
    np.testing.assert_allclose(p3, b.position)
    # a choice made on too few points gives way once the sampler has grasps of its own
    cfg.grasp.antipodal.sticky_m = 0.02
    f = P.GraspCandidate(a.position, z, x, 0.1, "fallback(9 points < 12) z-closing@+0.00")
    e.choice, e.grasps = None, [f]
    e.choose_grasp(0, np.eye(3))
    e.grasps = [b, P.GraspCandidate(a.position, z, x, 0.3, "antipodal w10mm")]
    p4, _, _ = e.choose_grasp(0, np.eye(3))
    np.testing.assert_allclose(p4, b.position)


@pytest.mark.parametrize("room_to_hook", [True, False])
def test_a_grasp_turned_with_an_ajar_door_stays_a_pinch_or_a_hook(room_to_hook):
    """Re-grasping a door left ajar, the candidates turn with it about the hinge; whether the
    pads fit behind the part (hook or pinch: the swing's pace and slip tests) goes with them."""
    e = CabinetEpisode(door_cfg(), "door")
    e.hinge = O.Hinge(-0.25, 0.3, -1.0, 0.55)
    g = P.GraspCandidate(np.array([-0.29, -0.2, 0.3]), np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]),
                         0.5, "bar", room_to_hook)
    turned = e._rotate_grasp(g, 0.3)
    assert turned.room_to_hook is room_to_hook
    assert (turned.score, turned.label) == (0.5, "bar")
    assert np.allclose(turned.position, O.rotate_about_hinge(g.position, e.hinge, 0.3))
    assert np.allclose(turned.approach_axis, O.hinge_rotation(e.hinge, 0.3) @ g.approach_axis)
    assert not np.allclose(turned.position, g.position)


@pytest.mark.parametrize("radius,expected", [(0.184, 0.05 / 0.184), (0.5, 0.10), (0.7, 0.10)])
def test_a_push_leads_by_an_angle_and_at_least_a_length_at_the_contact(radius, expected):
    # A refrigerator door's contact 18 cm from the hinge: 0.1 rad was 1.8 cm, inside the arm's
    # tracking error, and the door crept at 0.2 rad/s; wide doors keep their 0.1 rad.
    assert push_lead_rad(door_cfg().door, radius) == pytest.approx(expected)
    assert push_lead_rad(door_cfg("paper").door, radius) == pytest.approx(0.10)  # the seed's angle alone


def ajar_on(cfg, width_m: float, angle: float) -> bool:
    board = FeatureBoard()
    e = CabinetEpisode(cfg, "door")
    e.hinge = O.Hinge(-0.25, 0.3, -1.0, width_m)
    e.progress = angle
    board.update(**{EPISODE_KEY: e})
    return DoorAjar("DoorAjar", board, cfg).holds()


def test_a_wide_door_is_ajar_for_the_push_once_its_free_edge_is_out_a_narrow_one_at_the_angle():
    cfg = door_cfg()
    d = cfg.door
    wide = O.Hinge(-0.25, 0.3, -1.0, 0.56)
    at_gap = O.gap_angle(wide, d.push_min_gap_m)  # ~0.18 rad on a 56 cm door
    assert at_gap < d.push_min_rad
    assert not ajar_on(cfg, 0.56, at_gap - 0.01) and ajar_on(cfg, 0.56, at_gap + 0.01)
    # a 20 cm door's edge is 10 cm out only at 0.52 rad: the angle rules there
    assert not ajar_on(cfg, 0.20, d.push_min_rad - 0.01) and ajar_on(cfg, 0.20, d.push_min_rad + 0.01)
    paper = door_cfg("paper")
    assert not ajar_on(paper, 0.56, at_gap + 0.01) and ajar_on(paper, 0.56, paper.door.push_min_rad + 0.01)


@pytest.mark.parametrize("unseen_from_hand", [True, False])
def test_a_door_out_of_view_in_the_swing_is_where_the_hand_holding_it_says(unseen_from_hand):
    """A flap-up lifted past 1.45 rad left the cameras' view with the hand on it: the last reading,
    kept step after step, read as a stall at the door's stop, and the tree held it at 0.78 of its
    range. Unread, the door is where the hand is less the hand's lead when it was last read."""
    board, swing = swing_on_board(door_cfg(unseen_from_hand=unseen_from_hand), 0.0)
    e = swing.episode
    e.progress, e.read_now = 1.40, True
    e.history.append(1.40)
    swing.hand_angle = lambda: 1.43
    swing.observe()
    assert e.progress == pytest.approx(1.40)  # read: the reading stands
    for hand in (1.48, 1.53, 1.58):
        e.read_now = False  # the cloud gave no angle this step: the last one kept, as perception does
        e.history.append(e.progress)
        swing.hand_angle = lambda hand=hand: hand
        swing.observe()
    if unseen_from_hand:
        assert e.progress == pytest.approx(1.58 - 0.03) and e.history[-1] == pytest.approx(1.55)
        assert not e.stalled(2, swing.cfg.door.stall_rad)
    else:
        assert e.progress == pytest.approx(1.40) and e.stalled(2, swing.cfg.door.stall_rad)


@pytest.mark.parametrize("weak_pinch_arm_only,width_m,arm_only", [
    (True, 0.010, True),   # a 10 mm bar: the arm alone (the base's start jolted such bars out)
    (True, 0.030, False),  # a firm pinch: the whole body from the start
    (True, 0.0136, False),  # weak, but its pace (0.36 rad/s) beats the push's: it swings the door itself
    (True, 0.0, False),    # shut behind a part: a hook, not a pinch
    (False, 0.010, False)])
def test_a_weak_pinch_swings_with_the_arm_alone(weak_pinch_arm_only, width_m, arm_only):
    cfg = door_cfg(weak_pinch_arm_only=weak_pinch_arm_only)
    assert cfg.door.arc_arm_only_rad == 0.0  # otherwise every swing would start arm-only
    board, swing = swing_on_board(cfg, width_m)
    assert swing.arm_only is arm_only
    if arm_only:
        assert swing.arm_only_until == np.inf  # until an arm-only solve fails, however far it goes


def test_the_weak_pinch_rule_is_the_default_doors_only():
    assert CabinetPolicyConfig.load("OpenCabinetDoor", "default").door.weak_pinch_arm_only
    assert not CabinetPolicyConfig.load("OpenCabinetDoor", "paper").door.weak_pinch_arm_only


def test_a_weak_pinch_is_told_by_the_part_while_the_fingers_still_close():
    """The swing may start with the fingers still closing (17.6 mm on a 10 mm bar): the bar's seen
    extent across the chosen closing line tells the pinch is weak."""
    board, swing = swing_on_board(door_cfg(), 0.0176)
    e = board.get(EPISODE_KEY)
    e.handle = P.HandleEstimate(np.array([-0.29, -0.2, 0.3]), -0.3, -0.25, 0.010, 0.2, 50, True)
    candidate = P.GraspCandidate(np.array([-0.29, -0.2, 0.3]), np.array([0.0, 1.0, 0.0]),
                                 np.array([1.0, 0.0, 0.0]), 0.0, "bar")
    e.choice = GraspChoice(("bar", 0), np.eye(3), candidate)
    assert not swing.arm_only  # the fingers alone (17.6 mm) read as a firm pinch
    swing.initialise()  # the swing starts again, the bar's extent known
    assert swing.pinched and swing.weak_pinch() and swing.arm_only
    e.handle = P.HandleEstimate(np.array([-0.29, -0.2, 0.3]), -0.3, -0.25, 0.025, 0.2, 50, True)
    assert not swing.weak_pinch()  # a 25 mm grip: a firm pinch
