"""Contract tests of OpenCabinetDrawer-v0 / OpenCabinetDoor-v0 (docs/tasks.md)."""
import numpy as np
import pytest
import gymnasium as gym

import az_manipulator  # noqa: F401  (registers the tasks)
from task_checks import assert_random_actions_never_succeed
from az_manipulator import obs_format
from az_manipulator.sim import contract as C
from az_manipulator.sim.objects import splits
from az_manipulator.robot_geometry import START_ARM_QPOS, START_FINGER_QPOS
from az_manipulator.sim.single import only

pytestmark = pytest.mark.sim
TASKS = ["OpenCabinetDrawer-v0", "OpenCabinetDoor-v0"]


@pytest.fixture(scope="module")
def drawer_state_env():
    env = gym.make("OpenCabinetDrawer-v0", obs_mode="agent")
    yield env
    env.close()


@pytest.fixture(scope="module")
def door_state_env():
    env = gym.make("OpenCabinetDoor-v0", obs_mode="agent", split="test")
    yield env
    env.close()


def test_robot_dof_action_space_and_timing(drawer_state_env):
    env = drawer_state_env
    u = env.unwrapped
    assert env.action_space.shape == (13,)
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    assert u.agent.robot.max_dof == 13
    assert [j for j in u.agent.joint_names] == obs_format.SINGLE_ARM_JOINTS
    assert u.sim_freq == 500 and u.control_freq == 20
    assert env.spec.max_episode_steps == 200
    obs, info = env.reset(seed=0)
    assert obs["agent"].shape == (38,) and obs["agent"].dtype == np.float32
    steps, truncated = 0, False
    while not truncated:
        obs, _, terminated, truncated, info = env.step(np.zeros(13, np.float32))
        steps += 1
        assert not terminated
    assert steps == 200 and info["elapsed_steps"] == 200


def test_start_pose_is_contract(drawer_state_env):
    env = drawer_state_env
    u = env.unwrapped
    env.reset(seed=5)
    q = u.robot_qpos()
    assert np.allclose(q[4:11], START_ARM_QPOS, atol=1e-6)
    assert np.allclose(q[11:13], START_FINGER_QPOS, atol=1e-6)
    assert q[3] == pytest.approx(1e-4, abs=1e-6)


def test_start_distribution_and_joint_dynamics_over_levels(drawer_state_env):
    u = drawer_state_env.unwrapped
    for level in range(300):
        plan = u._plan_level(level)
        rel = np.asarray(plan.robot_xy) - np.asarray(C.CABINET_ROBOT_CENTER)
        d = np.linalg.norm(rel)
        t = np.arctan2(rel[1], rel[0]) % (2 * np.pi)
        assert 1.6 <= d <= 1.8
        assert 0.9 * np.pi - 1e-9 <= t <= 1.1 * np.pi + 1e-9
        yaw_err = (plan.robot_yaw - (t - np.pi) + np.pi) % (2 * np.pi) - np.pi
        assert abs(yaw_err) <= 0.05 * np.pi + 1e-9
        assert np.all((plan.joint_friction >= 0.05) & (plan.joint_friction <= 0.15))
        assert np.all((plan.joint_damping >= 5) & (plan.joint_damping <= 20))
    # the real joints carry the drawn values
    drawer_state_env.reset(seed=7)
    for j in u.cabinet.get_active_joints():
        pj = only(j)
        assert 0.05 <= pj.friction <= 0.15 and 5 <= pj.damping <= 20
        assert pj.stiffness == 0


def test_every_joint_starts_at_lower_limit(drawer_state_env):
    drawer_state_env.reset(seed=11)
    art = only(drawer_state_env.unwrapped.cabinet)
    lows = np.array([j.limit[0][0] for j in art.get_active_joints()])
    assert np.allclose(art.get_qpos(), lows, atol=1e-6)


def test_base_velocity_is_in_robot_frame(drawer_state_env):
    env = drawer_state_env
    u = env.unwrapped
    env.reset(seed=3)
    q0 = u.robot_qpos()
    a = np.zeros(13, np.float32)
    a[0] = 1.0  # forward in the robot frame
    for _ in range(10):
        env.step(a)
    q1 = u.robot_qpos()
    moved = q1[:2] - q0[:2]
    yaw = q0[2]
    heading = np.array([np.cos(yaw), np.sin(yaw)])
    assert np.linalg.norm(moved) > 0.15  # 0.5 m/s for 0.5 s, minus the low-pass rise
    assert np.dot(moved, heading) / np.linalg.norm(moved) > 0.99
    # yaw rate action turns the base, height action raises the body
    a = np.zeros(13, np.float32)
    a[2], a[3] = 0.5, 1.0
    for _ in range(4):
        env.step(a)
    q2 = u.robot_qpos()
    assert q2[2] - q1[2] > 0.2 and q2[3] - q1[3] > 0.05


def test_fingers_open_and_close_by_sign(drawer_state_env):
    env = drawer_state_env
    u = env.unwrapped
    env.reset(seed=3)
    a = np.zeros(13, np.float32)
    a[11:13] = 1.0
    for _ in range(10):
        env.step(a)
    assert u.robot_qpos()[11] > 0.035
    a[11:13] = -1.0
    for _ in range(10):
        env.step(a)
    assert u.robot_qpos()[11] < 0.005


def _hold_target(env, fraction, steps):
    u = env.unwrapped
    lo, hi = u.target_limits
    info, terminated = None, False
    for _ in range(steps):
        u.set_target_qpos(lo + fraction * (hi - lo))
        _, _, terminated, _, info = env.step(np.zeros(13, np.float32))
        if terminated:
            break
    return info, terminated


@pytest.mark.parametrize("fixture", ["drawer_state_env", "door_state_env"])
def test_success_needs_ten_held_steps(fixture, request):
    env = request.getfixturevalue(fixture)
    env.reset(seed=2)
    # Step 1 jumps the joint from closed to 95 %: open but not static. Steps 2..11 hold both
    # flags, so success comes exactly at step 11, not one step earlier.
    info, terminated = _hold_target(env, 0.95, 10)
    assert info["open_enough"] and info["hold_steps"] == 9 and not info["success"] and not terminated
    info, terminated = _hold_target(env, 0.95, 5)
    assert info["success"] and terminated
    assert info["elapsed_steps"] == 11
    env.reset(seed=2)
    info, terminated = _hold_target(env, 0.85, 30)
    assert not info["open_enough"] and not info["success"] and not terminated
    assert info["open_fraction"] == pytest.approx(0.85, abs=0.02)


def test_moving_link_is_not_static(door_state_env):
    env = door_state_env
    u = env.unwrapped
    env.reset(seed=4)
    lo, hi = u.target_limits
    for k in range(15):  # swing the open door back and forth fast: never static
        u.set_target_qpos(lo + (0.92 + 0.06 * (k % 2)) * (hi - lo))
        _, _, terminated, _, info = env.step(np.zeros(13, np.float32))
        assert not info["success"] and not terminated
    assert not info["link_static"]


def test_same_level_same_episode():
    env = gym.make("OpenCabinetDoor-v0", obs_mode="agent")
    try:
        a_obs, a_info = env.reset(seed=17)
        a_q = env.unwrapped.robot_qpos()
        a_limits = env.unwrapped.target_limits.copy()
        a_fric = [only(j).friction for j in env.unwrapped.cabinet.get_active_joints()]
        env.reset(seed=3)
        b_obs, b_info = env.reset(seed=17)
        assert a_info["model_id"] == b_info["model_id"] and a_info["target_index"] == b_info["target_index"]
        assert np.array_equal(a_obs["agent"], b_obs["agent"])
        assert np.array_equal(a_q, env.unwrapped.robot_qpos())
        assert np.array_equal(a_limits, env.unwrapped.target_limits)
        assert a_fric == [only(j).friction for j in env.unwrapped.cabinet.get_active_joints()]
    finally:
        env.close()


def _drive_into_cabinet(env, level: int, steps: int = 90) -> np.ndarray:
    """Robot joints and opening over ``steps`` of driving forward, arm moving: the robot reaches
    the cabinet (1.6-1.8 m away) and pushes on it."""
    env.reset(seed=level)
    u = env.unwrapped
    action = np.zeros(13, np.float32)
    action[0], action[3] = 1.0, -1.0  # base forward (robot frame), arm joint 1 turning
    rows = []
    for _ in range(steps):
        env.step(action)
        rows.append(np.r_[u.robot_qpos(), u.open_fraction()])
    return np.array(rows)


def test_a_level_replays_exactly_after_another_episode_of_its_model():
    """PhysX remembers contacts in a reused scene: the same pushing, replayed after an episode
    of the same model, once ended 1.2 cm apart. Every reset rebuilds the scene now."""
    env = gym.make("OpenCabinetDrawer-v0", obs_mode="agent", split="test")
    try:
        first = _drive_into_cabinet(env, 3)
        _drive_into_cabinet(env, 3)  # the same model played in between
        assert np.array_equal(first, _drive_into_cabinet(env, 3))
    finally:
        env.close()


def test_random_policy_never_succeeds():
    env = gym.make("OpenCabinetDrawer-v0", obs_mode="agent", split="test")
    try:
        assert_random_actions_never_succeed(env, seed=0, levels=3)
    finally:
        env.close()


@pytest.mark.parametrize("env_id", TASKS)
def test_bad_split_model_and_link_raise(env_id):
    with pytest.raises(ValueError, match="train"):
        gym.make(env_id, split="validation", obs_mode="agent")
    with pytest.raises(ValueError, match="valid"):
        gym.make(env_id, model_id="no-such-cabinet", obs_mode="agent")
    kind = "drawer" if "Drawer" in env_id else "door"
    entry = splits.cabinet_models(kind, "train")[0]
    with pytest.raises(ValueError, match="link_index"):
        gym.make(env_id, model_id=entry.model_id, link_index=entry.num_target_links, obs_mode="agent")


def test_one_model_and_link_like_the_original_ids():
    entry = splits.cabinet_models("drawer", "train")[0]
    env = gym.make("OpenCabinetDrawer-v0", model_id=entry.model_id, link_index=1, obs_mode="agent")
    try:
        for level in (0, 1, 2):
            _, info = env.reset(seed=level)
            assert info["model_id"] == entry.model_id and info["target_index"] == 1
    finally:
        env.close()


def test_render_device_error_points_to_doctor(monkeypatch):
    from az_manipulator.sim.tasks import registry

    class NoVulkan:
        def __init__(self, **kw):
            raise RuntimeError("failed to find a supported rendering device (vulkan)")

    monkeypatch.setattr(registry, "_load_class", lambda path: NoVulkan)
    with pytest.raises(registry.RenderDeviceError, match="az-manipulator doctor"):
        registry.make_challenge_env("x:y")
