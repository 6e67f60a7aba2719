"""The simulator under random and extreme actions, state-only: 200 steps x 20 levels x 4 tasks.

Every step must give a finite observation and finite info numbers, or end the episode with
``info["sim_unstable"]`` and a reason (with the last good observation, never a NaN one). A
blow-up is also forced (a NaN velocity put into the physics) to see that path work, in the
env and through the evaluator's episode record.
"""
from __future__ import annotations

import gc

import gymnasium as gym
import numpy as np
import pytest

import az_manipulator  # noqa: F401  (registers the -v0 ids)
from az_manipulator.evaluation.episode import base_record, run_episode
from az_manipulator.evaluation.policy_loading import PolicyFactory
from az_manipulator.sim.single import only

pytestmark = pytest.mark.sim

TASKS = ("OpenCabinetDrawer-v0", "OpenCabinetDoor-v0", "PushChair-v0", "MoveBucket-v0")
LEVELS = range(20)
STEPS = 200  # the contract's episode length
SUPPORT = "test_evaluation_support"


@pytest.fixture(autouse=True, scope="module")
def frozen_heap():
    """ManiSkill runs gc.collect() on every scene rebuild (most levels load another model);
    with the loaded libraries frozen out of the collector's sight it takes ms, not 0.3 s."""
    from az_manipulator.sim.tasks.registry import _load_class
    from az_manipulator.sim.tasks.registry_ids import TASK_CLASSES

    for path in TASK_CLASSES.values():
        _load_class(path)
    gc.collect()
    gc.freeze()
    yield
    gc.unfreeze()


def action_pattern(level: int, n: int, rng: np.random.Generator):
    """Level k plays pattern k % 4: uniform random; bang-bang (each entry +-1, switching at
    random); every entry flipping sign each step (the hardest on the drives); one extreme
    corner held throughout."""
    kind = level % 4
    corner = rng.choice([-1.0, 1.0], n)
    state = corner.copy()

    def next_action(step: int) -> np.ndarray:
        nonlocal state
        if kind == 0:
            return rng.uniform(-1, 1, n)
        if kind == 1:
            flip = rng.random(n) < 0.1
            state = np.where(flip, -state, state)
            return state
        if kind == 2:
            return corner * (1 if step % 2 == 0 else -1)
        return corner

    return next_action


def finite_numbers(info: dict) -> list[str]:
    """info entries that are numbers but not finite."""
    return [k for k, v in info.items() if isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
            and not np.isfinite(float(v))]


@pytest.mark.timeout(600)
@pytest.mark.parametrize("task", TASKS)
def test_random_and_extreme_actions_never_give_nan(task):
    env = gym.make(task, obs_mode="agent", split="test")
    unstable, steps = [], 0
    try:
        n = env.action_space.shape[0]
        for level in LEVELS:
            rng = np.random.default_rng(level)
            next_action = action_pattern(level, n, rng)
            obs, info = env.reset(seed=level)
            assert np.all(np.isfinite(obs["agent"])) and not finite_numbers(info), (level, info)
            for step in range(STEPS):
                obs, _, terminated, truncated, info = env.step(next_action(step).astype(np.float32))
                steps += 1
                assert np.all(np.isfinite(obs["agent"])), (level, step)
                assert obs in env.observation_space
                assert not finite_numbers(info), (level, step, info)
                if info["sim_unstable"]:
                    assert terminated and info["sim_unstable_reason"], info
                    unstable.append((level, step, info["sim_unstable_reason"]))
                if terminated or truncated:
                    break
    finally:
        env.close()
    print(f"\n{task}: {steps} steps over {len(LEVELS)} levels, {len(unstable)} unstable: {unstable}")
    assert steps >= len(LEVELS) * 10  # the episodes really ran


def _inject_robot_nan(env):
    art = only(env.unwrapped.agent.robot)
    qvel = art.get_qvel()
    qvel[4] = np.nan  # an arm joint
    art.set_qvel(qvel)


def _inject_object_nan(env):
    u = env.unwrapped
    art = next(a for name, a in u._articulations() if "panda" not in name)  # the task's object
    art.set_root_linear_velocity(np.array([np.nan, 0.0, 0.0]))
    art.set_qvel(np.full(art.dof, np.nan))


@pytest.mark.parametrize("task, inject", [("OpenCabinetDrawer-v0", _inject_robot_nan),
                                          ("PushChair-v0", _inject_object_nan),
                                          ("MoveBucket-v0", _inject_robot_nan),
                                          ("OpenCabinetDoor-v0", _inject_object_nan)])
def test_a_blow_up_ends_the_episode_with_sim_unstable(task, inject):
    env = gym.make(task, obs_mode="agent")
    try:
        env.reset(seed=3)
        zero = np.zeros(env.action_space.shape, np.float32)
        before, *_ = env.step(zero)
        inject(env)
        obs, reward, terminated, truncated, info = env.step(zero)
        assert terminated and info["sim_unstable"] and not info["success"] and reward == 0.0
        assert "non-finite" in info["sim_unstable_reason"], info["sim_unstable_reason"]
        assert np.array_equal(obs["agent"], before["agent"])  # the last good observation, not NaN
        again, *_, info = env.step(zero)  # stepping on anyway stays safe
        assert np.all(np.isfinite(again["agent"])) and info["sim_unstable"]
        obs, info = env.reset(seed=3)  # a rebuilt scene
        assert not info["sim_unstable"] and np.all(np.isfinite(obs["agent"]))
        obs, _, terminated, _, info = env.step(zero)
        assert not info["sim_unstable"] and not terminated and np.all(np.isfinite(obs["agent"]))
    finally:
        env.close()


def test_the_evaluator_records_sim_unstable_with_its_reason():
    env = gym.make("PushChair-v0", obs_mode="agent")
    policy = PolicyFactory(f"{SUPPORT}:AgentZeroPolicy", None).build_challenge("PushChair-v0")
    act = policy.act
    calls = {"n": 0}

    def act_then_blow_up(obs):
        calls["n"] += 1
        if calls["n"] == 3:
            _inject_robot_nan(env)
        return act(obs)

    policy.act = act_then_blow_up
    task = {"env": "PushChair-v0", "split": "train", "level": 2}
    try:
        record = run_episode(env, policy, task, base_record(task, "zero", None))
    finally:
        env.close()
    err = record["error"]
    assert err["where"] == "env_step" and err["type"] == "SimulatorUnstable"
    assert err["reason"].startswith("simulator unstable: non-finite") and record["steps"] == 3
    assert record["terminated"] and not record["success"] and record["flags"]["sim_unstable"] is True
