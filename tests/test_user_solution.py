"""The challenge entry point: UserPolicy(env_name) for each task, and the baselines."""
from __future__ import annotations

import numpy as np
import pytest

import user_solution
from az_manipulator import TASK_IDS, obs_format
from az_manipulator.policies.baselines import PlaceholderZeroPolicy, RandomPolicy, ZeroPolicy

ACTION_SIZE = {"OpenCabinetDrawer-v0": 13, "OpenCabinetDoor-v0": 13, "PushChair-v0": 22, "MoveBucket-v0": 22}


def fake_obs(env_name: str, n_points: int = 600, seed: int = 0) -> dict:
    task = env_name.rsplit("-v", 1)[0]
    n_agent = obs_format.agent_layout(obs_format.TASK_ARMS[task])["_size"].stop
    k = len(obs_format.TASK_SEG[task])
    rng = np.random.default_rng(seed)
    return {"agent": rng.normal(size=n_agent).astype(np.float32),
            "pointcloud": {"xyz": rng.normal(size=(n_points, 3)).astype(np.float32),
                           "rgb": rng.random((n_points, 3)).astype(np.float32),
                           "seg": rng.random((n_points, k)) > 0.9}}


@pytest.mark.parametrize("env_name", TASK_IDS)
def test_user_policy_acts_with_the_tasks_action_size(env_name):
    policy = user_solution.UserPolicy(env_name)
    assert policy.obs_mode == "pointcloud"
    policy.reset()
    for step in range(3):
        action = policy.act(fake_obs(env_name, seed=step))
        assert action.shape == (ACTION_SIZE[env_name],) and action.dtype == np.float32
        assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1)


@pytest.mark.parametrize("env_name", TASK_IDS)
def test_every_task_has_its_own_policy_not_a_placeholder(env_name):
    assert not user_solution.UserPolicy(env_name).is_placeholder


def test_unknown_env_is_refused():
    with pytest.raises(ValueError, match="Nope-v0"):
        user_solution.UserPolicy("Nope-v0")


def test_user_solution_does_not_import_the_simulator():
    import subprocess
    import sys

    code = ("import sys, user_solution, numpy as np; p = user_solution.UserPolicy('PushChair-v0'); "
            "pc = {'xyz': np.zeros((10, 3), np.float32), 'rgb': np.zeros((10, 3), np.float32), "
            "'seg': np.zeros((10, 1), bool)}; "
            "p.act({'agent': np.zeros(68, np.float32), 'pointcloud': pc}); "
            "bad = [m for m in ('sapien', 'mani_skill', 'torch') if m in sys.modules]; print(bad); "
            "sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_random_policy_is_seeded_by_the_episode():
    obs_a, obs_b = fake_obs("OpenCabinetDoor-v0", seed=1), fake_obs("OpenCabinetDoor-v0", seed=2)
    p, q = RandomPolicy("OpenCabinetDoor-v0"), RandomPolicy("OpenCabinetDoor-v0")
    first = [p.act(obs_a) for _ in range(3)]
    q.act(obs_b)  # another episode's history must not matter
    q.reset()
    assert all(np.array_equal(a, b) for a, b in zip(first, [q.act(obs_a) for _ in range(3)]))
    p.reset()
    assert not np.array_equal(p.act(obs_b), first[0])
    assert np.all(np.abs(first[0]) <= 1) and first[0].shape == (13,)


def test_zero_and_placeholder_baselines():
    assert not ZeroPolicy.is_placeholder and PlaceholderZeroPolicy.is_placeholder
    assert ZeroPolicy("MoveBucket-v0").act(fake_obs("MoveBucket-v0")).shape == (22,)
    # an env this module does not know: the size follows the agent vector
    assert ZeroPolicy("Other-v0").act({"agent": np.zeros(68)}).shape == (22,)


@pytest.mark.sim
@pytest.mark.timeout(180)
def test_user_policy_on_the_real_drawer_observation():
    import gymnasium as gym

    env = gym.make("OpenCabinetDrawer-v0", split="test", obs_mode=user_solution.UserPolicy.obs_mode,
                   camera_size=(100, 40))
    try:
        obs, _ = env.reset(seed=0)
        policy = user_solution.UserPolicy("OpenCabinetDrawer-v0")
        policy.reset()
        for _ in range(2):
            action = policy.act(obs)
            assert action.shape == env.action_space.shape and action.dtype == np.float32
            obs, *_ = env.step(action)
    finally:
        env.close()
