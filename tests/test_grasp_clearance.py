"""The hand-fits test of the cabinet grasp candidates (policies/cabinet/clearance.py)."""
import numpy as np
import pytest

from az_manipulator.policies.cabinet.clearance import obstacle_points, points_in_hand, rank_by_clearance
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.perception import APPROACH_CLOSED, GraspCandidate, grasp_rotation

CLEAR = CabinetPolicyConfig.load("OpenCabinetDrawer", "default").grasp.clearance
Y, Z = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])


def plane(x_range, y_range, z, step=0.01) -> np.ndarray:
    xs, ys = np.arange(*x_range, step), np.arange(*y_range, step)
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])


def candidate(closing, label) -> GraspCandidate:
    return GraspCandidate(np.array([-0.21, 0.0, 0.37]), closing, APPROACH_CLOSED.copy(), 0.0, label)


def test_the_hand_is_where_the_gripper_is_and_not_ahead_of_the_fingertips():
    R = grasp_rotation(APPROACH_CLOSED, Z, None)
    tcp = np.array([0.0, 0.0, 0.5])
    behind = tcp + np.array([-0.08, 0.0, 0.09])  # in the hand's body, 9 cm up its 21 cm width
    ahead = tcp + np.array([0.03, 0.0, 0.0])  # past the fingertips: the front the fingers close in front of
    between = tcp + np.array([0.0, 0.0, 0.0])  # between the open pads: where the handle goes
    assert points_in_hand(np.array([behind]), tcp, R, 0.08, 0.0) == 1
    assert points_in_hand(np.array([ahead, between]), tcp, R, 0.08, 0.0) == 0
    # Turned so the fingers close along y, the same point is beside the hand, not in it.
    assert points_in_hand(np.array([behind]), tcp, grasp_rotation(APPROACH_CLOSED, Y, None), 0.08, 0.0) == 0


def test_a_knob_under_an_overhanging_top_is_pinched_from_the_sides():
    """A table top 9 cm above the knob sticks out 6 cm past the drawer front: fingers above and
    below would put the hand into it, fingers left and right fit under it."""
    top = plane((-0.26, -0.08), (-0.27, 0.27), 0.46)
    ranked = rank_by_clearance([candidate(Z, "vertical"), candidate(Y, "horizontal")], top, CLEAR, 0.08,
                               lambda a, c: grasp_rotation(a, c, None))
    assert ranked[0].label == "horizontal"
    assert ranked[1].label.startswith("blocked(") and ranked[1].score == pytest.approx(CLEAR.penalty_m)


def test_nothing_around_keeps_the_order():
    grasps = [candidate(Z, "vertical"), candidate(Y, "horizontal")]
    ranked = rank_by_clearance(grasps, np.zeros((0, 3)), CLEAR, 0.08, lambda a, c: grasp_rotation(a, c, None))
    assert [g.label for g in ranked] == ["vertical", "horizontal"]


def test_obstacles_leave_out_the_target_its_handle_the_robot_and_far_points():
    xyz = np.array([[0.0, 0.0, 0.5], [0.0, 0.05, 0.5], [0.0, -0.05, 0.5], [0.0, 0.0, 0.6], [2.0, 0.0, 0.5],
                    [np.nan, 0.0, 0.5]])
    seg = np.zeros((len(xyz), 3), bool)
    seg[0, 0], seg[1, 1], seg[2, 2] = True, True, True  # handle, target link, robot
    out = obstacle_points({"xyz": xyz, "seg": seg}, 0, 1, 2, np.array([0.0, 0.0, 0.5]), 0.3)
    assert out.shape == (1, 3) and np.allclose(out[0], [0.0, 0.0, 0.6])


def test_the_paper_variants_never_test_the_hand():
    for task in ("OpenCabinetDrawer", "OpenCabinetDoor"):
        assert CabinetPolicyConfig.load(task, "default").grasp.clearance.check
        assert not CabinetPolicyConfig.load(task, "paper").grasp.clearance.check
