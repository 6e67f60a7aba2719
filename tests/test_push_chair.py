"""Contract tests of PushChair-v0 (docs/tasks.md, PushChair)."""
import numpy as np
import pytest
import gymnasium as gym
import sapien

import az_manipulator  # noqa: F401  (registers the tasks)
from task_checks import assert_levels_draw_split_models, assert_random_actions_never_succeed
from az_manipulator import obs_format
from az_manipulator.sim.objects import dual_arm_splits as reg
from az_manipulator.sim.objects.chair import generate_chair
from az_manipulator.sim.objects.export import export_partnet
from az_manipulator.sim.objects.loading import articulation_bounds
from az_manipulator.planar import wrap_angle
from az_manipulator.sim.tasks.push_chair import PushChairEnv
from az_manipulator.robot_geometry import START_ARM_QPOS
from az_manipulator.sim.single import only

pytestmark = pytest.mark.sim
ENV_ID = "PushChair-v0"


@pytest.fixture(scope="module")
def env():
    e = gym.make(ENV_ID, obs_mode="agent")
    yield e
    e.close()


def _angle(a, b):
    return abs(wrap_angle(a - b))


def _upright_at(u, xy, yaw=0.0):
    """The chair standing at ``xy`` with its resting height, turned to ``yaw``."""
    z = u.chair_pose().p[2]
    return sapien.Pose([xy[0], xy[1], z], [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)])


def test_action_agent_and_timing(env):
    u = env.unwrapped
    assert env.action_space.shape == (22,)
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    assert list(u.agent.joint_names) == obs_format.DUAL_ARM_JOINTS
    assert u.sim_freq == 500 and u.control_freq == 20 and env.spec.max_episode_steps == 200
    assert u.SOLVER_POSITION_ITERATIONS == 15
    obs, info = env.reset(seed=0)
    assert obs["agent"].shape == (68,) and obs["agent"].dtype == np.float32
    q = u.robot_qpos()
    assert q[3] == pytest.approx(0.9, abs=1e-6)  # PushChair start height
    assert np.allclose(q[4:11], START_ARM_QPOS) and np.allclose(q[13:20], START_ARM_QPOS)
    assert len(u._task_masks()) == 1


def test_start_distribution_over_levels(env):
    u = env.unwrapped
    for level in range(400):
        plan = u._plan_level(level)
        chair = np.asarray(plan.chair_xy)
        assert 0.8 <= np.linalg.norm(chair) <= 1.2
        to_target = np.arctan2(-chair[1], -chair[0])
        assert _angle(plan.chair_front_yaw, to_target) <= 0.4 * np.pi + 1e-9  # the seat looks at the target
        rel = np.asarray(plan.robot_xy) - chair
        assert 0.8 <= np.linalg.norm(rel) <= 1.2
        back_yaw = plan.chair_front_yaw + np.pi  # the robot stands behind the backrest
        assert _angle(np.arctan2(rel[1], rel[0]), back_yaw) <= 0.2 * np.pi + 1e-9
        facing = np.arctan2(-rel[1], -rel[0])
        assert _angle(plan.robot_yaw, facing) <= 0.05 * np.pi + 1e-9
        assert 0.05 <= plan.seat_friction <= 0.15 and 5 <= plan.seat_damping <= 15
        assert np.all((plan.joint_friction >= 0) & (plan.joint_friction <= 0.1))
        assert np.all((plan.joint_damping >= 0) & (plan.joint_damping <= 0.5))


@pytest.mark.parametrize("level", [1, 8])
def test_reset_puts_chair_robot_and_joints_where_the_plan_says(env, level):
    u = env.unwrapped
    _, info = env.reset(seed=level)
    plan = u._plan
    pose = u.chair_pose()
    assert np.allclose(pose.p[:2], plan.chair_xy, atol=1e-5)
    assert u.chair_front_yaw() == pytest.approx(plan.chair_front_yaw, abs=1e-4)
    assert articulation_bounds(u.chair)[0][2] == pytest.approx(0.0, abs=1e-4)  # wheels on the floor
    assert info["chair_standing"] and info["tilt"] < 1e-3
    q = u.robot_qpos()
    assert np.allclose(q[:2], plan.robot_xy, atol=1e-6) and q[2] == pytest.approx(plan.robot_yaw, abs=1e-6)
    for j in u.chair.get_active_joints():
        pj = only(j)
        if j.name == u.seat_joint_name:
            assert 0.05 <= pj.friction <= 0.15 and 5 <= pj.damping <= 15
        else:
            assert 0 <= pj.friction <= 0.1 and 0 <= pj.damping <= 0.5
        assert pj.stiffness == 0
    # it stands still on its own
    p0 = u.chair_pose().p.copy()
    for _ in range(20):
        env.step(np.zeros(22, np.float32))
    assert np.linalg.norm(u.chair_pose().p - p0) < 0.005


def test_upright_still_chair_at_target_succeeds_after_ten_steps(env):
    u = env.unwrapped
    env.reset(seed=4)
    u.set_chair_pose(_upright_at(u, (0.05, -0.03), yaw=0.7))
    u.set_chair_velocity()
    for step in range(1, 11):
        _, _, terminated, _, info = env.step(np.zeros(22, np.float32))
        assert info["chair_close_to_target"] and info["chair_standing"] and info["chair_static"]
        assert info["success"] == (step == 10) and terminated == (step == 10)
    assert info["dist_to_target"] < 0.07


def test_tilted_or_far_chair_never_succeeds(env):
    u = env.unwrapped
    env.reset(seed=4)
    tilt = np.radians(15)
    upright = _upright_at(u, (0.0, 0.0))
    tilted = sapien.Pose(upright.p + [0, 0, 0.1], [np.cos(tilt / 2), np.sin(tilt / 2), 0, 0])
    for _ in range(15):  # held tilted 15 degrees at the target
        u.set_chair_pose(tilted)
        u.set_chair_velocity()
        _, _, terminated, _, info = env.step(np.zeros(22, np.float32))
        assert not info["success"] and not terminated
    assert not info["chair_standing"] and info["chair_close_to_target"]
    assert info["tilt"] == pytest.approx(tilt, abs=0.05)
    env.reset(seed=4)
    u.set_chair_pose(_upright_at(u, (0.2, 0.0)))  # 0.2 m away: outside the 0.15 m circle
    for _ in range(15):
        _, _, terminated, _, info = env.step(np.zeros(22, np.float32))
        assert not info["success"] and not terminated
    assert not info["chair_close_to_target"] and info["chair_static"]


def test_moving_chair_is_not_static(env):
    u = env.unwrapped
    env.reset(seed=4)
    u.set_chair_pose(_upright_at(u, (0.0, 0.0)))
    u.set_chair_velocity(angular=(0.0, 0.0, 1.0))  # spinning at 1 rad/s about its column
    _, _, _, _, info = env.step(np.zeros(22, np.float32))
    assert not info["chair_static"]


def test_robot_driving_forward_pushes_the_chair(env):
    """The robot collides with the chair (it stands behind the backrest, facing it)."""
    u = env.unwrapped
    env.reset(seed=3)
    p0 = u.chair_pose().p.copy()
    action = np.zeros(22, np.float32)
    action[0] = 0.6  # forward, 0.3 m/s
    max_tilt = 0.0
    for _ in range(80):
        _, _, _, _, info = env.step(action)
        max_tilt = max(max_tilt, info["tilt"])
    assert np.linalg.norm(u.chair_pose().p[:2] - p0[:2]) > 0.2
    assert max_tilt < np.radians(10)


def test_same_level_same_episode(env):
    u = env.unwrapped
    env.reset(seed=13)
    a = (u.model_id, u.chair_pose(), u.chair_qpos(), u.robot_qpos(),
         [(only(j).friction, only(j).damping) for j in u.chair.get_active_joints()])
    env.reset(seed=2)
    env.reset(seed=13)
    b = (u.model_id, u.chair_pose(), u.chair_qpos(), u.robot_qpos(),
         [(only(j).friction, only(j).damping) for j in u.chair.get_active_joints()])
    assert a[0] == b[0]
    assert np.array_equal(a[1].p, b[1].p) and np.array_equal(a[1].q, b[1].q)
    assert np.array_equal(a[2], b[2]) and np.array_equal(a[3], b[3]) and a[4] == b[4]


def test_random_policy_never_succeeds(env):
    assert_random_actions_never_succeed(env, seed=0, levels=2)


def test_levels_pick_models_of_the_split_and_a_fixed_model_sticks():
    e = gym.make(ENV_ID, obs_mode="agent", split="test")
    try:
        assert_levels_draw_split_models(e, {m.model_id for m in reg.chair_models("test")})
    finally:
        e.close()
    e = gym.make(ENV_ID, obs_mode="agent", model_id="chair-train-007")
    try:
        _, info = e.reset(seed=5)
        assert info["model_id"] == "chair-train-007"
        assert {e.unwrapped._plan_level(level).entry.model_id for level in range(20)} == {"chair-train-007"}
    finally:
        e.close()


def test_bad_split_or_model_raise():
    with pytest.raises(ValueError, match="train"):
        PushChairEnv(split="val", obs_mode="agent")
    with pytest.raises(ValueError, match="chair-train-000"):
        PushChairEnv(model_id="chair-train-777", obs_mode="agent")
    with pytest.raises(ValueError, match="chair-test-000"):
        PushChairEnv(split="test", model_id="chair-train-001", obs_mode="agent")
    with pytest.raises(ValueError, match="not both"):
        PushChairEnv(model_id="chair-train-001", model_path="/nowhere", obs_mode="agent")


def test_partnet_folder_route(tmp_path):
    spec = generate_chair(reg.chair_models("train")[2].seed, 1.0)  # normalised, as PartNet ships it
    export_partnet(spec, tmp_path / "chair")
    e = gym.make(ENV_ID, obs_mode="agent", model_path=str(tmp_path / "chair"))
    try:
        _, info = e.reset(seed=3)
        u = e.unwrapped
        lo, hi = articulation_bounds(u.chair)
        assert hi[2] - lo[2] == pytest.approx(0.8 * spec.meta["height"], rel=0.01)  # contract scale 0.8
        assert lo[2] == pytest.approx(0.0, abs=1e-3)
        assert u.chair_front_yaw() == pytest.approx(u._plan.chair_front_yaw, abs=1e-3)
        assert u.seat_link.name != u.chair.links[0].name
        mu = [round(s.physical_material.static_friction, 4) for lk in u.chair.get_links()
              for s in only(lk).get_collision_shapes()]
        assert mu.count(1.0) == 5 and set(mu) == {0.1, 1.0}  # five wheel contacts at friction 1
        for _ in range(10):
            _, _, _, _, info = e.step(np.zeros(22, np.float32))
        assert info["chair_standing"] and info["chair_static"]
    finally:
        e.close()


def test_pointcloud_observation_and_cameras():
    e = gym.make(ENV_ID, camera_size=(100, 40))
    try:
        obs, _ = e.reset(seed=1)
        u = e.unwrapped
        pc = obs["pointcloud"]
        assert pc["seg"].shape[1] == 1 and pc["seg"].dtype == bool and pc["seg"].any()
        assert pc["xyz"].shape == pc["rgb"].shape and len(pc["xyz"]) == pc["seg"].shape[0]
        red = (pc["rgb"][:, 0] > 0.6) & (pc["rgb"][:, 1] < 0.2) & (pc["rgb"][:, 2] < 0.2)
        assert np.linalg.norm(pc["xyz"][red][:, :2], axis=1).max() < 0.2  # the target sphere, at the origin
        heights = [s.camera._render_cameras[0].get_global_pose().p[2] for s in u._sensors.values()]
        sizes = {(s.camera._render_cameras[0].width, s.camera._render_cameras[0].height) for s in u._sensors.values()}
        assert heights == pytest.approx([2.0] * 3)  # PushChair: cameras at 2.0 m
        assert sizes == {(100, 40)}
    finally:
        e.close()
