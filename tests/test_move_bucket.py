"""Contract tests of MoveBucket-v0 (docs/tasks.md, MoveBucket)."""
import numpy as np
import pytest
import gymnasium as gym
import sapien

import az_manipulator  # noqa: F401  (registers the tasks)
from task_checks import assert_levels_draw_split_models, assert_random_actions_never_succeed
from az_manipulator.sim.objects import dual_arm_splits as reg
from az_manipulator.sim.objects.bucket import generate_bucket
from az_manipulator.sim.objects.export import export_partnet
from az_manipulator.sim.tasks.move_bucket import MoveBucketEnv
from az_manipulator.sim.objects.loading import articulation_bounds, link_local_bounds
from az_manipulator.planar import wrap_angle
from az_manipulator.robot_geometry import START_ARM_QPOS
from az_manipulator.sim.single import only

pytestmark = pytest.mark.sim
ENV_ID = "MoveBucket-v0"
PLATFORM_TOP = 0.1


@pytest.fixture(scope="module")
def env():
    e = gym.make(ENV_ID, obs_mode="agent")
    yield e
    e.close()


def _angle(a, b):
    return abs(wrap_angle(a - b))


def _on_platform(u, xy=(0.0, 0.0), yaw=0.0):
    """The bucket resting on the platform at ``xy`` (its resting height above the floor kept)."""
    z = u.bucket_pose().p[2] + PLATFORM_TOP
    return sapien.Pose([xy[0], xy[1], z], [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)])


def _ball_inside(u):
    """World position of a ball resting on the bucket's floor, on its axis."""
    return (u.bucket_pose() * sapien.Pose([0, 0, u.bucket_meta["floor_height"] + 0.05 + 1e-3])).p


def test_action_agent_and_start_height(env):
    u = env.unwrapped
    assert env.action_space.shape == (22,)
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    obs, info = env.reset(seed=0)
    assert obs["agent"].shape == (68,)
    q = u.robot_qpos()
    assert q[3] == pytest.approx(0.5, abs=1e-6)  # MoveBucket start height
    assert np.allclose(q[4:11], START_ARM_QPOS) and np.allclose(q[13:20], START_ARM_QPOS)
    assert len(u._task_masks()) == 1


def test_platform_ball_and_handle_follow_the_contract(env):
    u = env.unwrapped
    env.reset(seed=0)
    shape = only(u.platform).find_component_by_type(sapien.physx.PhysxRigidStaticComponent).get_collision_shapes()[0]
    assert np.allclose(shape.half_size, [0.3, 0.3, 0.1]) and np.allclose(only(u.platform).pose.p, 0)
    ball = only(u.ball).find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
    (sphere,) = ball.get_collision_shapes()
    assert sphere.radius == pytest.approx(0.05)
    assert ball.mass == pytest.approx(1000 * 4 / 3 * np.pi * 0.05 ** 3, rel=1e-3)
    (joint,) = u.bucket.get_active_joints()
    lo, hi = only(joint).limit[0]
    natural = u.bucket_meta["handle_natural_range"]
    span = natural[1] - natural[0]
    assert (lo, hi) == pytest.approx((natural[0] + 0.1 * span, natural[1] - 0.1 * span), abs=1e-5)
    assert u.handle_qpos()[0] == pytest.approx(lo, abs=1e-3)  # starts at its lower limit
    assert u.bucket_meta["rim_height"] == u.rim_height and u.rim_graspable == u.bucket_meta["graspable"]


def test_start_distribution_over_levels(env):
    u = env.unwrapped
    for level in range(400):
        plan = u._plan_level(level)
        bucket = np.asarray(plan.bucket_xy)
        assert 0.8 <= np.linalg.norm(bucket) <= 1.2
        assert -np.pi <= plan.bucket_yaw <= np.pi
        rel = np.asarray(plan.robot_xy) - bucket
        assert 0.6 <= np.linalg.norm(rel) <= 0.8
        target_to_bucket = np.arctan2(bucket[1], bucket[0])  # the robot stands beyond the bucket
        assert _angle(np.arctan2(rel[1], rel[0]), target_to_bucket) <= 0.4 * np.pi + 1e-9
        assert _angle(plan.robot_yaw, np.arctan2(-rel[1], -rel[0])) <= 0.05 * np.pi + 1e-9


@pytest.mark.parametrize("level", [2, 9])
def test_reset_settles_the_ball_in_the_bucket_with_the_robot_still(env, level):
    u = env.unwrapped
    _, info = env.reset(seed=level)
    plan = u._plan
    pose = u.bucket_pose()
    assert np.allclose(pose.p[:2], plan.bucket_xy, atol=5e-3)
    assert abs(articulation_bounds(u.bucket)[0][2]) < 3e-3  # on the floor
    assert info["ball_in_bucket"] and info["bucket_standing"] and info["bucket_static"]
    local = (pose.inv() * sapien.Pose(u.ball_position())).p
    assert local[2] == pytest.approx(u.bucket_meta["floor_height"] + 0.05, abs=5e-3)  # resting on the floor
    assert 25 <= u.settle_steps < 500
    q = u.robot_qpos()
    assert np.allclose(q[:2], plan.robot_xy, atol=1e-6) and q[2] == pytest.approx(plan.robot_yaw, abs=1e-6)
    ball0 = u.ball_position()
    for _ in range(10):
        _, _, _, _, info = env.step(np.zeros(22, np.float32))
    assert np.linalg.norm(u.ball_position() - ball0) < 2e-3 and info["bucket_static"]


def test_bucket_on_platform_with_ball_succeeds_after_ten_steps(env):
    u = env.unwrapped
    env.reset(seed=3)
    u.set_bucket_pose(_on_platform(u, (0.1, -0.05), yaw=1.0))
    u.set_ball_position(_ball_inside(u))
    for step in range(1, 11):
        _, _, terminated, _, info = env.step(np.zeros(22, np.float32))
        assert info["ball_in_bucket"] and info["bucket_close_to_target"] and info["bucket_standing"]
        assert info["success"] == (step == 10) and terminated == (step == 10)


def test_no_success_without_the_ball_or_off_the_platform_or_tilted(env):
    u = env.unwrapped
    env.reset(seed=3)
    u.set_bucket_pose(_on_platform(u))
    u.set_ball_position([0.6, 0.6, 0.05])  # on the floor beside the platform
    for _ in range(15):
        _, _, terminated, _, info = env.step(np.zeros(22, np.float32))
        assert not info["success"] and not terminated
    assert not info["ball_in_bucket"] and info["bucket_close_to_target"] and info["bucket_static"]
    env.reset(seed=3)
    far = u.bucket_pose()
    far = sapien.Pose([0.42, 0.0, far.p[2]], far.q)  # on the floor, 0.42 m from the target
    u.set_bucket_pose(far)
    u.set_ball_position(_ball_inside(u))
    for _ in range(15):
        _, _, terminated, _, info = env.step(np.zeros(22, np.float32))
        assert not info["success"] and not terminated
    assert info["ball_in_bucket"] and not info["bucket_close_to_target"]
    env.reset(seed=3)
    tilt = np.radians(25)  # above 0.1 pi
    for _ in range(12):
        upright = _on_platform(u)
        u.set_bucket_pose(sapien.Pose(upright.p + [0, 0, 0.1], [np.cos(tilt / 2), np.sin(tilt / 2), 0, 0]))
        u.set_ball_position(_ball_inside(u))
        _, _, terminated, _, info = env.step(np.zeros(22, np.float32))
        assert not info["success"] and not terminated
    assert not info["bucket_standing"]


def test_robot_driving_forward_hits_the_bucket(env):
    """The robot collides with the bucket (it starts 0.6-0.8 m away, facing it)."""
    u = env.unwrapped
    env.reset(seed=5)
    p0 = u.bucket_pose().p.copy()
    action = np.zeros(22, np.float32)
    action[0] = 0.6  # forward, 0.3 m/s
    for _ in range(60):
        env.step(action)
    assert np.linalg.norm(u.bucket_pose().p[:2] - p0[:2]) > 0.05


def test_same_level_same_episode(env):
    u = env.unwrapped

    def state():
        return (u.model_id, u.bucket_pose().p.copy(), u.bucket_pose().q.copy(), u.ball_position(), u.handle_qpos(),
                u.robot_qpos(), u.settle_steps)

    env.reset(seed=21)
    a = state()
    env.reset(seed=4)
    env.reset(seed=21)
    b = state()
    assert a[0] == b[0] and a[6] == b[6]
    for x, y in zip(a[1:6], b[1:6]):
        assert np.allclose(x, y, atol=1e-6)


def test_same_level_same_episode_after_random_steps_on_its_model():
    """Same model played again after 40 random steps: the settle replays up to PhysX's float noise."""
    e = gym.make(ENV_ID, obs_mode="agent", model_id="bucket-train-003")
    try:
        u = e.unwrapped
        e.reset(seed=7)
        a = (u.bucket_pose().p.copy(), u.ball_position(), u.settle_steps)
        rng = np.random.default_rng(0)
        for _ in range(40):
            e.step(rng.uniform(-1, 1, 22).astype(np.float32))
        e.reset(seed=7)
        assert u.settle_steps == a[2]
        assert np.allclose(u.bucket_pose().p, a[0], atol=1e-5) and np.allclose(u.ball_position(), a[1], atol=1e-5)
    finally:
        e.close()


def test_random_policy_never_succeeds(env):
    assert_random_actions_never_succeed(env, seed=1, levels=2)


def test_levels_pick_models_of_the_split_and_bad_names_raise():
    e = gym.make(ENV_ID, obs_mode="agent", split="test")
    try:
        assert_levels_draw_split_models(e, {m.model_id for m in reg.bucket_models("test")})
    finally:
        e.close()
    with pytest.raises(ValueError, match="test"):
        MoveBucketEnv(split="dev", obs_mode="agent")
    with pytest.raises(ValueError, match="bucket-train-000"):
        MoveBucketEnv(model_id="bucket-train-099", obs_mode="agent")


def test_partnet_folder_route(tmp_path):
    seed = reg.bucket_models("train")[1].seed  # a wide-lip bucket
    spec = generate_bucket(seed, 1.0)  # normalised, as PartNet ships it
    export_partnet(spec, tmp_path / "bucket")
    e = gym.make(ENV_ID, obs_mode="agent", model_path=str(tmp_path / "bucket"))
    try:
        _, info = e.reset(seed=6)
        u = e.unwrapped
        assert info["ball_in_bucket"] and info["bucket_standing"]
        ref = generate_bucket(seed, 0.3).meta
        assert u.rim_height == pytest.approx(ref["rim_height"]) and u.rim_graspable is False
        lo, hi = link_local_bounds(u.body_link)
        assert np.sort(hi - lo) == pytest.approx(np.sort(np.subtract(*ref["body_bbox"][::-1])), abs=2e-3)
        (joint,) = u.bucket.get_active_joints()
        assert only(joint).limit[0] == pytest.approx([-0.4 * np.pi, 0.4 * np.pi], abs=1e-5)
    finally:
        e.close()


def test_pointcloud_has_one_robot_mask_and_cameras_at_1_5_m():
    e = gym.make(ENV_ID, camera_size=(100, 40))
    try:
        obs, _ = e.reset(seed=2)
        u = e.unwrapped
        pc = obs["pointcloud"]
        assert pc["seg"].shape[1] == 1 and pc["seg"].any()
        heights = [s.camera._render_cameras[0].get_global_pose().p[2] for s in u._sensors.values()]
        assert heights == pytest.approx([1.5] * 3)  # MoveBucket: cameras at 1.5 m
        assert not pc["seg"][np.linalg.norm(pc["xyz"][:, :2] - u.bucket_pose().p[:2], axis=1) < 0.1].any()
    finally:
        e.close()
