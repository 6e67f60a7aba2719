"""The evaluator against the real OpenCabinetDrawer-v0 (agent observations: no cameras, fast)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from az_manipulator.evaluation import cli
from test_evaluation_support import SUPPORT

pytestmark = pytest.mark.sim
ENV = "OpenCabinetDrawer-v0"


def _run(tmp_path, capsys, policy, *args):
    rc = cli.main(["--env", ENV, "--split", "test", "--policy", f"{SUPPORT}:{policy}", "--out", str(tmp_path),
                   "--no-progress", "--camera-size", "100x40", *args])
    out = capsys.readouterr().out
    recs = {r["level"]: r for r in map(json.loads, (tmp_path / "episodes.jsonl").read_text().splitlines())}
    return rc, out, recs


@pytest.mark.timeout(180)
def test_real_drawer_env_two_workers(tmp_path, capsys):
    rc, out, recs = _run(tmp_path, capsys, "AgentZeroPolicy", "--levels", "0-1", "--workers", "2")
    assert rc == 0 and sorted(recs) == [0, 1]
    for r in recs.values():
        assert r["error"] is None, r["error"]
        assert r["steps"] == 200 and r["truncated"] and not r["success"]  # standing still opens nothing
        assert r["model_id"].startswith("drawer-test-") and isinstance(r["target_index"], int)
        assert {"open_enough", "link_static", "success"} <= set(r["flags"])
    assert ENV in out and "0.000" in out


@pytest.mark.timeout(180)
def test_real_drawer_env_maniskill2_policy(tmp_path, capsys):
    rc, _, recs = _run(tmp_path, capsys, "ManiSkill2Policy", "--levels", "3")
    assert rc == 0 and recs[3]["error"] is None and recs[3]["steps"] == 200


@pytest.mark.timeout(120)
def test_real_render_camera_frame_is_captioned():
    from az_manipulator.evaluation.envs import make_env
    from az_manipulator.evaluation.video import caption, frame_from_env

    env = make_env(ENV, "train", "agent", (100, 40), render=True)
    try:
        env.reset(seed=0)
        frame = frame_from_env(env)
    finally:
        env.close()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 1
    captioned = caption(frame, ["state: approach_handle"])
    assert captioned.shape == frame.shape and not np.array_equal(captioned[:20], frame[:20])


@pytest.mark.timeout(180)
def test_dual_arm_tasks_run_through_the_same_evaluator(tmp_path, capsys):
    rc = cli.main(["--env", "PushChair-v0,MoveBucket-v0", "--split", "test", "--levels", "0", "--workers", "2",
                   "--policy", f"{SUPPORT}:AgentZeroPolicy", "--out", str(tmp_path), "--no-progress"])
    capsys.readouterr()
    recs = [json.loads(line) for line in (tmp_path / "episodes.jsonl").read_text().splitlines()]
    assert rc == 0 and sorted(r["env"] for r in recs) == ["MoveBucket-v0", "PushChair-v0"]
    assert all(r["error"] is None and r["steps"] == 200 and "success" in r["flags"] for r in recs)
