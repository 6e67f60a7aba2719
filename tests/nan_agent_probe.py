"""Run by test_fuzz_policies.py in a fresh process, so that a process death (Drake aborting on a
NaN joint vector did exactly that) shows as a failed test instead of taking pytest down.

For each task given on the command line: ``UserPolicy(env)`` sees a recorded test-split
observation, then the same observation with NaN at one index of the agent vector, for every
index. One JSON line per task on stdout: per index the action's shape, whether it is finite and
in [-1, 1], and the failure reason, or the ObservationError's message; then whether a good
frame after the last bad one gave a finite action again.
"""
from __future__ import annotations

import json
import sys

import numpy as np

from az_manipulator.obs_format import ObservationError
from az_manipulator.perception.fixtures import fixture_paths, load_fixture
from user_solution import UserPolicy


def outcome(policy, obs) -> dict:
    try:
        action = policy.act(obs)
    except ObservationError as err:
        return {"error": str(err)}
    a = np.asarray(action)
    return {"shape": list(a.shape), "finite": bool(np.all(np.isfinite(a))),
            "in_range": bool(np.all(np.abs(a) <= 1.0)), "reason": policy.failure_reason}


def probe(env_name: str) -> dict:
    task = env_name.split("-")[0]
    good = load_fixture(fixture_paths(task, "test")[0]).frames[0].obs
    policy = UserPolicy(env_name)
    results = []
    for i in range(len(good["agent"])):
        policy.reset()
        policy.act(good)
        bad = {**good, "agent": good["agent"].copy()}
        bad["agent"][i] = np.nan
        results.append({"index": i, **outcome(policy, bad)})
        print(f"{env_name} index {i} done", file=sys.stderr, flush=True)  # where a death happened
    return {"env": env_name, "results": results, "after": outcome(policy, good)}


if __name__ == "__main__":
    for name in sys.argv[1:]:
        print(json.dumps(probe(name)), flush=True)
