"""Privileged oracles get the simulator after each reset; other policies never do."""
import gymnasium as gym

import test_evaluation_support as fakes
from az_manipulator.evaluation.episode import base_record, run_episode
from az_manipulator.evaluation.policy_loading import LoadedPolicy


def _run(policy_obj):
    env = gym.make(fakes.FAKE_ID)
    loaded = LoadedPolicy(policy_obj, "challenge", "agent")
    task = {"env": fakes.FAKE_ID, "split": "test", "level": 2}
    record = run_episode(env, loaded, task, base_record(task, "x:y", None))
    return env, record


def test_privileged_policy_is_bound_to_the_unwrapped_env():
    p = fakes.PrivilegedPolicy(fakes.FAKE_ID)
    env, record = _run(p)
    assert record["error"] is None and record["privileged"] is True
    assert p.bound == [env.unwrapped]


def test_ordinary_policy_is_not_privileged():
    p = fakes.AgentZeroPolicy(fakes.FAKE_ID)
    _, record = _run(p)
    assert record["privileged"] is False and not hasattr(p, "bound")
