"""act() survives anything: recorded test-split observations (tests/data) spoiled one way or
several at once, for all four task policies in both variants (default, paper).

What each case must get (README, "Reliability"):
- a NaN / inf / impossible value anywhere in the agent vector: the robot holds still (zero
  velocities) with ``failure_reason`` naming the entry, and carries on when good frames return;
- any spoiled cloud (NaN / inf / far points, empty or full masks, no points, many points,
  other dtypes), other dtypes of the agent vector: a finite action in [-1, 1];
- a malformed observation (keys, shapes, non-numeric dtypes): ObservationError naming the field;
never another exception, never a dead process (the NaN-at-every-index sweep runs in a
subprocess: Drake aborting the process on a NaN is what started this).
"""
from __future__ import annotations

import json
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import user_solution
from az_manipulator.control.action import finger_indices
from az_manipulator.obs_format import TASK_ARMS, ObservationError, agent_layout
from az_manipulator.perception.fixtures import fixture_paths, load_fixture

TESTS_DIR = Path(__file__).resolve().parent
ENVS = ("OpenCabinetDrawer-v0", "OpenCabinetDoor-v0", "PushChair-v0", "MoveBucket-v0")
VARIANTS = ("default", "paper")
CHALLENGE_POINTS = 3 * 400 * 160  # the full-size cloud
BAD_VALUES = (np.nan, np.inf, -np.inf, 1e30, -1e30, 1e6)  # each beyond every limit of the agent vector
FUZZ = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow],
                database=None)


def task_of(env: str) -> str:
    return env.split("-")[0]


@lru_cache(maxsize=None)
def frames(env: str) -> tuple[dict, ...]:
    """Observations of two recorded test episodes, in order."""
    paths = fixture_paths(task_of(env), "test")[:2]
    assert paths, f"no recorded observations for {env} in tests/data"
    return tuple(fr.obs for p in paths for fr in load_fixture(p).frames)


@lru_cache(maxsize=None)
def policy(env: str, variant: str, twin: int = 0):
    return user_solution.UserPolicy(env, config=variant)


def velocity_entries(env: str) -> np.ndarray:
    arms = TASK_ARMS[task_of(env)]
    n = 13 if arms == "single" else 22
    fingers = [i for idx in finger_indices(arms).values() for i in idx]
    return np.setdiff1d(np.arange(n), fingers)


def assert_good_action(action, env: str) -> None:
    n = 13 if TASK_ARMS[task_of(env)] == "single" else 22
    a = np.asarray(action)
    assert a.shape == (n,) and a.dtype == np.float32
    assert np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1.0), a


def copy_obs(obs: dict) -> dict:
    return {"agent": np.array(obs["agent"]), "pointcloud": {k: np.array(v) for k, v in obs["pointcloud"].items()}}


# ---------------------------------------------------------------------- spoilers
# Each is (name, parameters); ``spoil`` applies a list of them to a copy of an observation.
agent_values = st.tuples(st.just("agent_values"),
                         st.lists(st.tuples(st.integers(0, 67), st.sampled_from(BAD_VALUES)), min_size=1, max_size=4))
agent_dtype = st.tuples(st.just("agent_dtype"), st.sampled_from(["float64", "float16", "int32", "int64"]))
cloud = st.one_of(
    st.tuples(st.just("xyz_nan"), st.floats(0.0, 1.0)),  # this fraction of the rows
    st.tuples(st.just("xyz_all"), st.sampled_from([np.inf, -np.inf, np.nan])),
    st.tuples(st.just("xyz_far"), st.sampled_from([1e4, 1e30, 3e38])),  # some rows scaled far away
    st.tuples(st.just("xyz_dtype"), st.sampled_from(["float64", "float16", "int16"])),
    st.tuples(st.just("masks"), st.sampled_from(["none", "all", "random"])),
    st.tuples(st.just("seg_dtype"), st.sampled_from(["uint8", "float32", "float32_nan"])),
    st.tuples(st.just("rgb"), st.sampled_from(["nan", "huge", "uint8"])),
    st.tuples(st.just("empty"), st.just(0)),
    st.tuples(st.just("tile"), st.integers(2, 4)),
)
spoilers = st.lists(st.one_of(agent_values, agent_dtype, cloud), min_size=1, max_size=3)


def spoil(obs: dict, spoils: list, seed: int = 0) -> dict:
    obs = copy_obs(obs)
    pc = obs["pointcloud"]
    rng = np.random.default_rng(seed)
    for name, arg in spoils:
        n = len(pc["xyz"])
        if name == "agent_values":
            agent = np.asarray(obs["agent"], np.float64)
            for i, v in arg:
                agent[i % len(agent)] = v
            obs["agent"] = agent
        elif name == "agent_dtype":
            with np.errstate(over="ignore", invalid="ignore"):
                obs["agent"] = np.asarray(obs["agent"]).astype(arg)
        elif name == "xyz_nan":
            pc["xyz"] = pc["xyz"].astype(np.float32)
            pc["xyz"][rng.random(n) < arg] = np.nan
        elif name == "xyz_all":
            pc["xyz"] = np.full((n, 3), arg, np.float32)
        elif name == "xyz_far":
            pc["xyz"] = pc["xyz"].astype(np.float64)
            pc["xyz"][rng.random(n) < 0.2] *= arg
        elif name == "xyz_dtype":
            with np.errstate(invalid="ignore"):
                pc["xyz"] = pc["xyz"].astype(arg)
        elif name == "masks":
            pc["seg"] = {"none": np.zeros_like(pc["seg"]), "all": np.ones_like(pc["seg"]),
                         "random": rng.random(pc["seg"].shape) < 0.5}[arg]
        elif name == "seg_dtype":
            seg = pc["seg"].astype(np.uint8 if arg == "uint8" else np.float32)
            if arg == "float32_nan":
                seg[rng.random(seg.shape) < 0.1] = np.nan
            pc["seg"] = seg
        elif name == "rgb":
            pc["rgb"] = {"nan": np.full_like(pc["rgb"], np.nan), "huge": pc["rgb"] * 1e6,
                         "uint8": (pc["rgb"] * 255).astype(np.uint8)}[arg]
        elif name == "empty":
            for key in pc:
                pc[key] = pc[key][:0]
        elif name == "tile":
            for key in pc:
                pc[key] = np.concatenate([pc[key]] * arg)
    return obs


def bad_agent_indices(obs: dict) -> list[int]:
    """Entries of the spoiled agent vector that are NaN / inf / beyond any limit."""
    with np.errstate(invalid="ignore", over="ignore"):
        a = np.asarray(obs["agent"], np.float64)
        return np.flatnonzero(~(np.abs(a) <= 100.0)).tolist()


# ---------------------------------------------------------------------- tests
@pytest.mark.timeout(300)
def test_nan_at_any_agent_index_in_a_fresh_process():
    """The issue's case, all four tasks: no death, and a finite action in [-1, 1] that holds still."""
    proc = subprocess.run([sys.executable, str(TESTS_DIR / "nan_agent_probe.py"), *ENVS], capture_output=True,
                          text=True, timeout=280, cwd=TESTS_DIR.parent)
    assert proc.returncode == 0, f"probe died (rc {proc.returncode}):\n{proc.stderr[-2000:]}"
    lines = [json.loads(line) for line in proc.stdout.splitlines()]
    assert [d["env"] for d in lines] == list(ENVS)
    for d in lines:
        n_agent = agent_layout(TASK_ARMS[task_of(d["env"])])["_size"].stop
        assert [r["index"] for r in d["results"]] == list(range(n_agent))
        for r in d["results"]:
            assert "error" not in r, r  # a NaN value is a broken frame, not a malformed observation
            assert r["finite"] and r["in_range"], r
            assert r["reason"].startswith("bad observation") and f"obs['agent'][{r['index']}]" in r["reason"], r
        assert d["after"]["finite"] and not (d["after"]["reason"] or "").startswith("bad observation")


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("env", ENVS)
@FUZZ
@given(spoils=spoilers, frame=st.integers(0, 7), seed=st.integers(0, 2**16))
def test_spoiled_observation_gives_a_finite_action(env, variant, spoils, frame, seed):
    good = frames(env)
    p = policy(env, variant)
    p.reset()
    p.act(good[0])
    bad = spoil(good[frame % len(good)], spoils, seed)
    action = p.act(bad)
    assert_good_action(action, env)
    wrong = bad_agent_indices(bad)
    if wrong:  # held still, and says which entry
        assert p.failure_reason.startswith("bad observation") and f"obs['agent'][{wrong[0]}]" in p.failure_reason
        assert np.all(action[velocity_entries(env)] == 0)
    else:
        assert not (p.failure_reason or "").startswith("bad observation")


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("env", ENVS)
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
@given(pattern=st.lists(st.booleans(), min_size=4, max_size=8), index=st.integers(0, 67),
       value=st.sampled_from(BAD_VALUES))
def test_bad_frames_hold_still_and_good_frames_carry_on(env, variant, pattern, index, value):
    """A policy that sees bad frames in between must, on every good frame, be where a twin that
    saw only the good frames is (same tree node, same failure report)."""
    good = frames(env)
    p, twin = policy(env, variant), policy(env, variant, twin=1)
    p.reset()
    twin.reset()
    k = 0
    for bad_frame in [False] + pattern + [False]:
        if bad_frame:
            bad = spoil(good[k % len(good)], [("agent_values", [(index, value)])])
            action = p.act(bad)
            assert_good_action(action, env)
            assert np.all(action[velocity_entries(env)] == 0)
            assert p.failure_reason.startswith("bad observation, holding still")
            assert f"obs['agent'][{index % len(bad['agent'])}]" in p.failure_reason
            continue
        obs = good[k % len(good)]
        k += 1
        assert_good_action(p.act(obs), env)
        assert_good_action(twin.act(obs), env)
        assert p.behavior_state == twin.behavior_state
        assert p.failure_reason == twin.failure_reason


STRUCTURE_CASES = [
    ("no pointcloud", lambda o: {"agent": o["agent"]}, "pointcloud"),
    ("rgbd instead", lambda o: {"agent": o["agent"], "rgbd": {}}, "pointcloud"),
    ("short agent", lambda o: {**o, "agent": o["agent"][:-1]}, "obs['agent']"),
    ("agent of strings", lambda o: {**o, "agent": o["agent"].astype(str)}, "obs['agent']"),
    ("agent of objects", lambda o: {**o, "agent": o["agent"].astype(object)}, "obs['agent']"),
    ("complex agent", lambda o: {**o, "agent": o["agent"].astype(complex)}, "obs['agent']"),
    ("agent a scalar", lambda o: {**o, "agent": 3.0}, "obs['agent']"),
    ("xyz flat", lambda o: {**o, "pointcloud": {**o["pointcloud"], "xyz": o["pointcloud"]["xyz"].ravel()}},
     "obs['pointcloud']['xyz']"),
    ("xyz of strings", lambda o: {**o, "pointcloud": {**o["pointcloud"], "xyz": o["pointcloud"]["xyz"].astype(str)}},
     "obs['pointcloud']['xyz']"),
    ("seg one mask short", lambda o: {**o, "pointcloud": {**o["pointcloud"], "seg": o["pointcloud"]["seg"][:, :-1]}},
     "obs['pointcloud']['seg']"),
    ("rgb fewer rows", lambda o: {**o, "pointcloud": {**o["pointcloud"], "rgb": o["pointcloud"]["rgb"][1:]}},
     "obs['pointcloud']['rgb']"),
    ("not a dict", lambda o: [o["agent"]], "dict"),
]


@pytest.mark.parametrize("env", ENVS)
@pytest.mark.parametrize("case, make, field", STRUCTURE_CASES, ids=[c[0] for c in STRUCTURE_CASES])
def test_malformed_observation_names_the_field(env, case, make, field):
    p = policy(env, "default")
    p.reset()
    good = frames(env)[0]
    with pytest.raises(ObservationError) as err:
        p.act(make(copy_obs(good)))
    assert field in str(err.value)
    assert_good_action(p.act(good), env)  # and the policy still works


@pytest.mark.parametrize("env", ENVS)
def test_cloud_twice_the_challenge_size(env):
    good = frames(env)[0]
    n = len(good["pointcloud"]["xyz"])
    big = spoil(good, [("tile", int(np.ceil(2 * CHALLENGE_POINTS / n)))])
    p = policy(env, "default")
    p.reset()
    assert len(big["pointcloud"]["xyz"]) >= 2 * CHALLENGE_POINTS
    assert_good_action(p.act(big), env)
