"""The edge grip of a door just ajar, on hand-built episodes (no simulator): where the fingers go
either side of the free edge, when the hand fits there, a thin pinch that only cracks the door
open and hands it over, and the tree branch that runs it (off in the default variant)."""
import numpy as np
import pytest

from az_manipulator.behavior import FeatureBoard
from az_manipulator.policies.cabinet import opening as O
from az_manipulator.policies.cabinet import perception as P
from az_manipulator.policies.cabinet.behaviours import FINGER_WIDTH, Q, TCP, ApproachRamp
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.episode import EPISODE_KEY, CabinetEpisode, GraspChoice
from az_manipulator.policies.cabinet.opening_behaviours import (EDGE_GRIPS_PER_EPISODE, DoorCracked, SwingDoorArc,
                                                                edge_grip_allowed)
from az_manipulator.policies.cabinet.tree import door_tree

DOOR = "OpenCabinetDoor"
HINGE = O.Hinge(-0.25, 0.3, -1.0, 0.55)  # left hinge at y = 0.3, the free edge at y = -0.25
BACK_M = 0.10


def door_cfg(variant="default", **door):
    cfg = CabinetPolicyConfig.load(DOOR, variant)
    for k, v in door.items():
        setattr(cfg.door, k, v)
    return cfg


def test_the_fingers_go_either_side_of_the_free_edge_pointing_along_the_panel():
    d = door_cfg().door
    geo = O.EdgeGripGeometry(HINGE, np.array([-0.29, -0.2, 0.3]), d, BACK_M)
    middle = HINGE.x_m - d.panel_thickness_m / 2
    np.testing.assert_allclose(geo.contact, [middle, -0.25 + d.edge_depth_m, 0.3])  # inside the edge, mid-panel
    np.testing.assert_allclose(geo.out, geo.contact - [0.0, BACK_M, 0.0])  # the pre-grasp beyond the edge
    front = HINGE.x_m - d.panel_thickness_m
    np.testing.assert_allclose(geo.side, [front - d.edge_front_m, geo.out[1], 0.3])  # first in front of the door
    R = geo.R_WG_closed
    np.testing.assert_allclose(R[:, 2], [0.0, 1.0, 0.0])  # approach towards the hinge
    np.testing.assert_allclose(np.abs(R[:, 1]), [1.0, 0.0, 0.0])  # closing across the panel's thickness
    for angle in (0.12, 0.9):
        p = geo.at(geo.contact, angle)
        assert O.radius_from_hinge(p, HINGE) == pytest.approx(O.radius_from_hinge(geo.contact, HINGE))
        # still on the panel's mid-plane: the bearing turned with the door
        turn = O.bearing_about_hinge(p, HINGE) - O.bearing_about_hinge(geo.contact, HINGE)
        assert HINGE.open_sign * turn == pytest.approx(angle)


def test_the_free_edge_gap_and_the_angle_that_opens_it():
    a = O.gap_angle(HINGE, 0.07)
    assert O.edge_gap_m(HINGE, a) == pytest.approx(0.07)
    assert a == pytest.approx(np.arcsin(0.07 / 0.55))
    assert O.edge_gap_m(HINGE, -0.1) == 0.0 and O.edge_gap_m(HINGE, 2.5) == pytest.approx(0.55)


class FakeRobot:
    dt_s = 0.1
    kinematics = None

    def held_target(self, q):
        return q.copy()


def episode_on_board(cfg, bar_width_m=0.010, obstacles=None):
    """A closed left-hinged door with a horizontal bar near its free edge, the pinch chosen."""
    board = FeatureBoard()
    e = CabinetEpisode(cfg, "door")
    e.hinge = HINGE
    centre = np.array([-0.29, -0.2, 0.3])
    e.handle = P.HandleEstimate(centre, -0.3, -0.27, 0.2, bar_width_m, 50, True)
    e.handle_p = centre.copy()
    e.progress = 0.0
    closing = np.array([0.0, 0.0, 1.0])  # across the horizontal bar
    cand = P.GraspCandidate(centre, closing, P.APPROACH_CLOSED.copy(), 0.0, "z-closing@+0.00", False)
    e.choice = GraspChoice(("z-closing@+0.00", 0), P.grasp_rotation(cand.approach_axis, closing, None), cand)
    if obstacles is not None:
        e.add_obstacles(obstacles)
    X = np.eye(4)
    X[:3, 3] = centre
    board.update(**{EPISODE_KEY: e, Q: np.zeros(13), TCP: X, FINGER_WIDTH: 0.023, "tcp_speed": 0.0})
    return board, e


def neighbour_front(y0: float, y1: float) -> np.ndarray:
    """Points of a closed front beside the free edge (y0..y1), in the door's closed plane."""
    y, z = np.meshgrid(np.linspace(y0, y1, 30), np.linspace(0.2, 0.4, 20))
    return np.column_stack([np.full(y.size, -0.27), y.ravel(), z.ravel()])


def test_the_hand_fits_at_the_edge_only_where_nothing_stands_beyond_it():
    cfg = door_cfg(edge_grip=True)
    angle = O.gap_angle(HINGE, cfg.door.crack_gap_m)
    _, free = episode_on_board(cfg)
    assert edge_grip_allowed(free, cfg, angle)
    _, double = episode_on_board(cfg, obstacles=neighbour_front(-0.45, -0.26))  # a second door beside it
    assert not edge_grip_allowed(double, cfg, angle)
    free.edge_grips = EDGE_GRIPS_PER_EPISODE
    assert not edge_grip_allowed(free, cfg, angle)
    _, off = episode_on_board(door_cfg(edge_grip=False))
    assert not edge_grip_allowed(off, door_cfg(edge_grip=False), angle)


def test_door_cracked_needs_the_edge_out_and_less_than_the_push_angle():
    cfg = door_cfg(edge_grip=True)
    board, e = episode_on_board(cfg)
    cond = DoorCracked("DoorCracked", board, cfg)
    d = cfg.door
    e.progress = O.gap_angle(HINGE, d.edge_min_gap_m) - 0.01
    assert not cond.holds()
    e.progress = O.gap_angle(HINGE, d.edge_min_gap_m) + 0.01
    assert cond.holds()
    e.progress = d.edge_max_rad + 0.01  # the push branch's
    assert not cond.holds()


def crack_swing(cfg, bar_width_m):
    board, e = episode_on_board(cfg, bar_width_m)
    swing = SwingDoorArc("SwingOpen", board, FakeRobot(), cfg, cfg.door.goal_rad)
    swing.initialise()
    return board, e, swing


@pytest.mark.parametrize("edge_grip,bar_m,cracks", [(True, 0.010, True), (True, 0.020, False), (False, 0.010, False)])
def test_only_a_thin_pinch_cracks_the_door_and_only_with_the_edge_grip_on(edge_grip, bar_m, cracks):
    _, _, swing = crack_swing(door_cfg(edge_grip=edge_grip), bar_m)
    assert swing.pinched and swing.cracking == cracks
    if cracks:  # the arm alone, slower than the pinch's pace
        assert swing.arm_only and swing.speed_rad_s <= door_cfg().door.crack_speed_rad_s


def test_a_crack_waits_for_the_pads_then_hands_the_door_over_once_the_edge_is_out():
    cfg = door_cfg(edge_grip=True)
    board, e, swing = crack_swing(cfg, 0.010)
    cmd = swing.command()  # the fingers are still closing: hold, do not pull yet
    assert not cmd.gripper_targets and np.array_equal(cmd.joint_target, swing.q0)
    for width in (0.012, 0.0101, 0.0101, 0.0101, 0.0101):
        board.set(FINGER_WIDTH, width)
        swing.fingers.see(width)
    assert swing.fingers.settled_m == pytest.approx(0.0101)
    e.progress = O.gap_angle(HINGE, cfg.door.crack_gap_m) - 0.01
    assert swing.cracked() is None
    e.progress = O.gap_angle(HINGE, cfg.door.crack_gap_m) + 0.01
    reason = swing.failure()
    assert reason is not None and "edge grip takes it" in reason and "10.1 mm" in reason


def test_a_swing_on_the_edge_holds_while_the_fingers_are_on_the_panel():
    cfg = door_cfg(edge_grip=True)
    board, e = episode_on_board(cfg)
    swing = SwingDoorArc("SwingByEdge", board, FakeRobot(), cfg, cfg.door.goal_rad, by_edge=True)
    swing.initialise()
    assert not swing.pinched and not swing.cracking  # a hook: the full pace
    assert swing.speed_rad_s == cfg.door.pull_speed_rad_s
    board.set(FINGER_WIDTH, 0.018)
    assert swing.holding() and not swing.grip_lost()
    board.set(FINGER_WIDTH, 0.001)  # shut: the panel is out of them
    assert not swing.holding() and swing.grip_lost()
    assert "slipped" in swing.slipped()


def branch_names(node) -> set:
    return {node.name} | {n for c in getattr(node, "children", []) for n in branch_names(c)} | (
        branch_names(node.decorated) if hasattr(node, "decorated") else set())


@pytest.mark.parametrize("variant,edge_grip,expected", [("default", None, False), ("default", True, True),
                                                         ("paper", None, False)])
def test_the_edge_branch_is_in_the_tree_only_where_the_config_asks(variant, edge_grip, expected):
    cfg = door_cfg(variant) if edge_grip is None else door_cfg(variant, edge_grip=edge_grip)
    tree = door_tree(FeatureBoard(), FakeRobot(), cfg)
    assert ("EdgeBranch" in branch_names(tree)) == expected


def test_the_approach_ramp_goes_straight_in_a_step_a_tick_and_stops_on_the_pose():
    R = np.eye(3)  # approach axis +z
    p = np.array([0.5, 0.0, 1.0])
    ramp = ApproachRamp(step_m=0.02, back_m=0.05)
    points = [ramp.next(p, R) for _ in range(4)]
    np.testing.assert_allclose([q[2] for q in points], [0.97, 0.99, 1.0, 1.0])
    np.testing.assert_allclose([q[:2] for q in points], [p[:2]] * 4)
    assert ramp.issued
    ramp.reset()
    assert not ramp.issued
    np.testing.assert_allclose(ramp.next(p, R), [0.5, 0.0, 0.97])
