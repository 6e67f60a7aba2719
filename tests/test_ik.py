"""Drake kinematics of the mobile panda: joint mapping, FK against hand-computed transforms, IK."""
import math
from pathlib import Path

import numpy as np
import pytest

from az_manipulator.obs_format import DUAL_ARM_JOINTS, SINGLE_ARM_JOINTS
from az_manipulator.planning.ik import GripperTarget, IKConfig, RobotKinematics, rotation_angle, vector_angle
from az_manipulator.planning.robot_model import tcp_link
from az_manipulator.planning.target_sampling import sample_targets

N_TARGETS = 200


@pytest.fixture(scope="module")
def single():
    return RobotKinematics("single")


@pytest.fixture(scope="module")
def dual():
    return RobotKinematics("dual")


def transform(x=0.0, y=0.0, z=0.0, yaw=0.0):
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    T[:3, 3] = [x, y, z]
    return T


def test_config_loads_from_yaml():
    cfg = IKConfig.load()
    assert cfg.body_distance.min_distance_m > 0 and cfg.solver in ("auto", "snopt", "ipopt")


@pytest.mark.parametrize("arms,names", [("single", SINGLE_ARM_JOINTS), ("dual", DUAL_ARM_JOINTS)])
def test_joint_mapping_matches_drake_joints(arms, names, single, dual):
    kin = single if arms == "single" else dual
    m = kin.model
    assert m.joint_names == names
    q = 0.01 * np.arange(1, len(names) + 1)  # a distinct value per joint
    m.plant.SetPositions(m.context, m.to_drake(q))
    for i, name in enumerate(names):
        joint = m.plant.GetJointByName(name)
        assert joint.num_positions() == 1
        assert joint.GetOnePosition(m.context) == pytest.approx(q[i]), name
    np.testing.assert_array_equal(m.from_drake(m.to_drake(q)), q)


def test_yaw_is_continuous_and_limits_come_from_urdf(single):
    m = single.model
    yaw = m.index("root_z_rotation_joint")
    assert np.isinf(m.lower[yaw]) and np.isinf(m.upper[yaw])
    h = m.index("linear_actuator_height")
    assert (m.lower[h], m.upper[h]) == (0.0, 1.6)
    j4 = m.index("right_panda_joint4")
    assert (m.lower[j4], m.upper[j4]) == pytest.approx((-3.0718, -0.0698))


def test_fk_of_base_moves_matches_hand_computed_transform(single):
    """Base x, y, yaw and height act on the whole arm as T(x, y, 0) Rz(yaw) T(0, 0, dh)."""
    q0 = single.model.start_configuration(height=0.2)
    X0 = single.tcp_pose(q0, "right")
    q = q0.copy()
    q[:4] = [0.7, -1.2, 0.9, 0.2 + 0.35]
    expected = transform(0.7, -1.2, 0.0, 0.9) @ transform(z=0.35) @ X0
    np.testing.assert_allclose(single.tcp_pose(q, "right"), expected, atol=1e-9)
    # the shoulder sits where the URDF puts it: body_link 0.1315 above the height joint, joint1 offset
    shoulder = single.model.frame_pose(q, "right_panda_link1")[:3, 3]
    hand = transform(0.7, -1.2, 0.0, 0.9) @ np.array([0.08083, -0.3012, 0.55 + 0.1315 + 0.2885, 1.0])
    np.testing.assert_allclose(shoulder, hand[:3], atol=1e-9)


def test_tcp_sits_on_the_hand_axis(single):
    """The TCP is 0.1034 m along the hand's +z (its approach axis)."""
    q = single.model.start_configuration()
    hand = single.model.frame_pose(q, "right_panda_hand")
    tcp = single.tcp_pose(q, "right")
    np.testing.assert_allclose(tcp[:3, 3], hand[:3, 3] + 0.1034 * hand[:3, 2], atol=1e-9)
    np.testing.assert_allclose(tcp[:3, :3], hand[:3, :3], atol=1e-9)


def urdf_fk(urdf_path, q_by_joint, link):
    """World pose of ``link`` composed joint by joint from the URDF text: an FK independent of Drake."""
    import xml.etree.ElementTree as ET
    from scipy.spatial.transform import Rotation

    joints = {j.find("child").get("link"): j for j in ET.parse(urdf_path).getroot().findall("joint")}
    chain = []
    while link in joints:
        chain.append(joints[link])
        link = joints[link].find("parent").get("link")
    T = np.eye(4)
    for j in reversed(chain):
        origin = j.find("origin")
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        J = np.eye(4)
        J[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()  # URDF: Rz(yaw) Ry(pitch) Rx(roll)
        J[:3, 3] = xyz
        axis_el = j.find("axis")
        axis = np.array([float(v) for v in axis_el.get("xyz").split()]) if axis_el is not None else np.array([1.0, 0, 0])
        M = np.eye(4)
        qj = q_by_joint.get(j.get("name"), 0.0)
        if j.get("type") in ("revolute", "continuous"):
            M[:3, :3] = Rotation.from_rotvec(axis * qj).as_matrix()
        elif j.get("type") == "prismatic":
            M[:3, 3] = axis * qj
        T = T @ J @ M
    return T


@pytest.mark.parametrize("arms", ["single", "dual"])
def test_fk_matches_urdf_composed_by_hand(arms, single, dual):
    kin = single if arms == "single" else dual
    rng = np.random.default_rng(5)
    src = kin.model.panda_urdf_source
    for _ in range(5):
        q = rng.uniform(np.maximum(kin.model.lower, -2.0), np.minimum(kin.model.upper, 2.0))
        by_name = dict(zip(kin.joint_names, q))
        for side in kin.sides:
            np.testing.assert_allclose(kin.tcp_pose(q, side), urdf_fk(src, by_name, tcp_link(side)), atol=1e-9)


def check_independently(kin, q, targets):
    """Tolerances re-checked here, not trusting the solver or RobotKinematics.check."""
    poses = kin.forward(q)
    for t in targets:
        X = poses[tcp_link(t.side)]
        assert np.linalg.norm(X[:3, 3] - t.position) <= t.pos_tol
        assert rotation_angle(t.rotation, X[:3, :3]) <= t.rot_tol
        d = np.linalg.norm(X[:3, 3] - kin.body_point(q))
        assert d >= kin.config.body_distance.min_distance_m
    assert np.all(q >= kin.model.lower) and np.all(q <= kin.model.upper)


def test_random_reachable_targets_single_arm(single):
    q0 = single.model.start_configuration(height=0.5)
    targets = sample_targets(single, q0, N_TARGETS, np.random.default_rng(7))
    results = [single.solve_ik(q0, t) for t in targets]
    rate = np.mean([r.success for r in results])
    assert rate >= 0.95, [r.failure for r in results if not r.success][:5]
    for r, t in zip(results, targets):
        if r.success:
            check_independently(single, r.q, t)
            np.testing.assert_array_equal(r.q[11:], q0[11:])  # fingers are not IK's business
        else:
            assert r.q is None and r.failure


def test_unreachable_target_fails_with_a_message(single):
    q0 = single.model.start_configuration(height=0.5)
    fixed_base = single.joint_mask(base=False, yaw=False, height=False)
    far = single.tcp_pose(q0, "right")[:3, 3] + [10.0, 0.0, 0.0]
    r = single.solve_ik(q0, [GripperTarget("right", far, pos_tol=0.01)], movable=fixed_base)
    assert not r.success and r.q is None
    assert "position error" in r.failure and "right" in r.failure


def test_masked_joints_do_not_move(single):
    q0 = single.model.start_configuration(height=0.5)
    X = single.tcp_pose(q0, "right")
    target = GripperTarget("right", X[:3, 3] + [0.05, 0.0, -0.05], X[:3, :3], 0.005, 0.05)
    r = single.solve_ik(q0, [target], movable=single.joint_mask(base=False, yaw=False, height=False))
    assert r.success, r.failure
    np.testing.assert_array_equal(r.q[:4], q0[:4])
    assert not np.allclose(r.q[4:11], q0[4:11])


def test_yaw_window_bounds_the_continuous_joint(single):
    q0 = single.model.start_configuration(height=0.5)
    q0[2] = 6.0  # far from 0: the bound must follow the current yaw
    X = single.tcp_pose(q0, "right")
    behind = transform(yaw=math.pi * 0.9) @ X  # the same grasp turned nearly about the origin
    r = single.solve_ik(q0, [GripperTarget("right", behind[:3, 3], behind[:3, :3], 0.01, 0.05)])
    assert r.success, r.failure
    assert abs(r.q[2] - q0[2]) <= single.config.yaw_window_rad + 1e-9


def test_axis_only_target_leaves_roll_free(single):
    q0 = single.model.start_configuration(height=0.5)
    X = single.tcp_pose(q0, "right")
    target = GripperTarget.approach("right", X[:3, 3] + [0.0, 0.0, 0.1], [0.0, 0.0, -1.0], 0.005, 0.05)
    r = single.solve_ik(q0, [target])
    assert r.success, r.failure
    Xs = single.tcp_pose(r.q, "right")
    assert vector_angle(Xs[:3, 2], np.array([0.0, 0.0, -1.0])) <= 0.05


def test_body_distance_keeps_gripper_out_of_the_torso(single):
    q0 = single.model.start_configuration(height=0.5)
    near_chest = single.body_point(q0) + [0.1, 0.0, 0.0]
    r = single.solve_ik(q0, [GripperTarget("right", near_chest, pos_tol=0.01)],
                        movable=single.joint_mask(base=False, yaw=False, height=False))
    assert not r.success and "distance" in r.failure


def test_dual_arm_two_targets(dual):
    q0 = dual.model.start_configuration(height=0.5)
    targets = sample_targets(dual, q0, 10, np.random.default_rng(3))
    results = [dual.solve_ik(q0, t, warm_start="last") for t in targets]
    assert np.mean([r.success for r in results]) >= 0.9
    for r, t in zip(results, targets):
        if r.success:
            check_independently(dual, r.q, t)


def test_wrong_side_is_refused(single):
    with pytest.raises(ValueError, match="left"):
        single.solve_ik(single.model.start_configuration(), [GripperTarget("left", np.zeros(3))])


def test_policy_side_never_imports_the_simulator():
    import subprocess
    import sys
    code = ("import sys, numpy as np\n"
            "import az_manipulator.planning.ik, az_manipulator.planning.target_sampling\n"
            "import az_manipulator.control, az_manipulator.behavior\n"
            "from az_manipulator.planning.ik import RobotKinematics\n"
            "RobotKinematics('single').forward(np.zeros(13))\n"
            "bad = [m for m in sys.modules if m.split('.')[0] in ('mani_skill', 'sapien')]\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_ipopt_fallback_solves_too():
    from dataclasses import replace
    kin = RobotKinematics("single", replace(IKConfig.load(), solver="ipopt"))
    assert kin.solver_name.lower() == "ipopt"
    q0 = kin.model.start_configuration(height=0.5)
    targets = sample_targets(kin, q0, 5, np.random.default_rng(11))
    results = [kin.solve_ik(q0, t) for t in targets]
    assert sum(r.success for r in results) >= 4
    for r, t in zip(results, targets):
        if r.success:
            check_independently(kin, r.q, t)


def test_stripped_urdf_has_no_meshes(single):
    from az_manipulator.planning.robot_model import drake_urdf
    text = drake_urdf("dual").read_text()
    assert "filename=" not in text and "<mimic" not in text and "<visual" not in text


def test_a_solve_stuck_at_its_start_is_solved_again():
    """Recorded from a door swing (test level 38, step 136): SNOPT returned the start itself,
    1 cm off on a 2 cm tolerance, every step, and the door stalled at 1.15 rad."""
    case = np.load(Path(__file__).parent / "data" / "ik_stalled_door_swing.npz")
    kin = RobotKinematics("single")
    target = GripperTarget("right", case["position"], case["rotation"], float(case["pos_tol"]), float(case["rot_tol"]))
    r = kin.solve_ik(case["q"], [target], movable=case["movable"])
    assert r.success, r.failure
    assert r.errors["right"]["pos_m"] < kin.config.stuck_retry.min_error_fraction * float(case["pos_tol"])
    assert not np.allclose(r.q, case["q"])


def test_free_about_holds_one_axis_and_lets_the_hand_turn_about_it(single):
    """A hand on a bar along a horizontal hinge: the bar's axis (TCP x) must stay put, the turn
    about it may fall short of a pitch the arm cannot reach (a full orientation target fails)."""
    q0 = single.model.start_configuration(height=0.5)
    X = single.tcp_pose(q0, "right")
    fixed_base = single.joint_mask(base=False, yaw=False, height=False)
    c, s = np.cos(2.8), np.sin(2.8)
    R = X[:3, :3] @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])  # turned 2.8 rad about TCP x
    full = single.solve_ik(q0, [GripperTarget("right", X[:3, 3], R, 0.01, 0.05)], movable=fixed_base)
    free = single.solve_ik(q0, [GripperTarget("right", X[:3, 3], R, 0.01, 0.05, free_about=np.array([1.0, 0, 0]))],
                           movable=fixed_base)
    assert free.success, free.failure
    Xs = single.tcp_pose(free.q, "right")
    assert vector_angle(Xs[:3, 0], R[:, 0]) <= 0.05 and np.linalg.norm(Xs[:3, 3] - X[:3, 3]) <= 0.01
    if full.success:  # the arm reached the whole turn: the free target must have got near it too
        assert vector_angle(Xs[:3, 2], R[:, 2]) <= 0.5
    with pytest.raises(ValueError, match="free_about"):
        GripperTarget("right", X[:3, 3], R, free_about=np.array([2.0, 0, 0]))
    with pytest.raises(ValueError, match="free_about"):
        GripperTarget("right", X[:3, 3], None, free_about=np.array([1.0, 0, 0]))
