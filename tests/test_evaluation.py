"""The evaluator on a fake env (fast): backends, resume, crash isolation, timeouts, results
files, bad input. The fakes live in test_evaluation_support.py."""
from __future__ import annotations

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from az_manipulator.evaluation import cli
from az_manipulator.evaluation.episode import InvalidAction, check_action
from az_manipulator.evaluation.levels import LevelSpecError, parse_levels, read_level_file
from az_manipulator.evaluation.metrics import wilson_interval
from az_manipulator.evaluation.policy_loading import CHALLENGE, MANISKILL2, interface_of
from test_evaluation_support import CRASH_LEVEL, RESET_FAIL_LEVEL, FAKE_ENV, FAKE_MAX_STEPS, ManiSkill2Policy, SUPPORT

TESTS_DIR = Path(__file__).resolve().parent
REPO = TESTS_DIR.parent


def fake_steps(level: int) -> int:
    return 3 + level % 4 if level % 2 == 0 else FAKE_MAX_STEPS


def run_cli(capsys, out, *args, policy="AgentZeroPolicy", env=FAKE_ENV):
    argv = ["--env", env, "--out", str(out), "--no-progress", "--camera-size", "10x4", *args]
    if policy is not None:
        argv += ["--policy", policy if ":" in policy else f"{SUPPORT}:{policy}"]
    rc = cli.main(argv)
    captured = capsys.readouterr()
    return rc, captured.out, captured.err


def records(out) -> list[dict]:
    return [json.loads(line) for line in (Path(out) / "episodes.jsonl").read_text().splitlines()]


def by_level(out) -> dict[int, dict]:
    return {r["level"]: r for r in records(out)}


# ---------------------------------------------------------------------- small parts
def test_level_ranges():
    assert parse_levels("0-99") == list(range(100))
    assert parse_levels("3,5,7-9") == [3, 5, 7, 8, 9]
    assert parse_levels(" 4 , 2,2 ") == [2, 4]
    for bad in ("5-", "a-b", "9-3", "", "1,,x", "-3"):
        with pytest.raises(LevelSpecError, match="level"):
            parse_levels(bad)


def test_level_file(tmp_path):
    f = tmp_path / "levels.txt"
    f.write_text("# held-out levels\n1 2\n5-7, 9\n")
    assert read_level_file(f) == [1, 2, 5, 6, 7, 9]
    with pytest.raises(LevelSpecError, match="nope.txt"):
        read_level_file(tmp_path / "nope.txt")


def test_wilson_interval_matches_the_textbook():
    lo, hi = wilson_interval(5, 10)
    assert (round(lo, 4), round(hi, 4)) == (0.2366, 0.7634)
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and round(hi, 4) == 0.2775
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_action_check_names_the_problem():
    assert check_action(np.zeros(13), (13,)).dtype == np.float32
    with pytest.raises(InvalidAction, match=r"shape \(12,\)"):
        check_action(np.zeros(12), (13,))
    with pytest.raises(InvalidAction, match="NaN"):
        check_action(np.full(13, np.nan), (13,))
    with pytest.raises(InvalidAction, match="numeric"):
        check_action(["a"] * 13, (13,))


def test_interface_detection():
    import user_solution

    assert interface_of(user_solution.UserPolicy) == CHALLENGE
    assert interface_of(ManiSkill2Policy) == MANISKILL2


# ---------------------------------------------------------------------- runs
def test_process_backend_two_workers(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "4")  # the workers must pin it back to 1
    rc, out, _ = run_cli(capsys, tmp_path, "--levels", "0-5", "--workers", "2", policy="ThreadEnvPolicy")
    assert rc == 0
    recs = by_level(tmp_path)
    assert sorted(recs) == list(range(6))
    for level, r in recs.items():
        assert r["success"] == (level % 2 == 0) and r["steps"] == fake_steps(level)
        assert r["behavior_state"] == "OMP_NUM_THREADS=1,LP_NUM_THREADS=1,MKL_NUM_THREADS=1"
        assert r["model_id"] == f"fake-train-{level % 3}" and r["error"] is None
        assert r["act_latency"]["n"] == r["steps"] and r["act_latency"]["p99_ms"] >= r["act_latency"]["p50_ms"]
    assert sorted(p.name for p in (tmp_path / "logs").iterdir()) == ["worker-0.log", "worker-1.log"]
    assert "0.500" in out and "95% CI" in out


@pytest.mark.timeout(120)
def test_ray_backend(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "4")
    rc, _, _ = run_cli(capsys, tmp_path, "--levels", "0-3", "--workers", "2", "--backend", "ray",
                       policy="ThreadEnvPolicy")
    assert rc == 0
    recs = by_level(tmp_path)
    assert sorted(recs) == [0, 1, 2, 3]
    assert [recs[i]["success"] for i in range(4)] == [True, False, True, False]
    assert all(r["behavior_state"].startswith("OMP_NUM_THREADS=1,LP_NUM_THREADS=1") for r in recs.values())


def test_resume_runs_only_what_is_missing(tmp_path, capsys):
    rc, out, _ = run_cli(capsys, tmp_path, "--levels", "0-1")
    assert rc == 0 and "2 episodes run, 0 already recorded" in out
    first = {r["level"]: r["wall_time_s"] for r in records(tmp_path)}
    rc, out, _ = run_cli(capsys, tmp_path, "--levels", "0-3")
    assert rc == 0 and "2 episodes run, 2 already recorded" in out
    recs = records(tmp_path)
    assert sorted(r["level"] for r in recs) == [0, 1, 2, 3]  # nothing repeated
    assert {r["level"]: r["wall_time_s"] for r in recs if r["level"] < 2} == first
    # another policy in the same folder is another set of episodes
    rc, out, _ = run_cli(capsys, tmp_path, "--levels", "0-1", policy="FailureReasonPolicy")
    assert "2 episodes run, 0 already recorded" in out


def _cli_process(out, levels, extra_env=None):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(TESTS_DIR), os.environ.get("PYTHONPATH", "")]))
    cmd = [sys.executable, "-m", "az_manipulator.evaluation", "--env", FAKE_ENV, "--levels", levels,
           "--policy", f"{SUPPORT}:SlowEverywherePolicy", "--out", str(out), "--no-progress"]
    return subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_lines(out, n, proc, limit_s=60):
    path = Path(out) / "episodes.jsonl"
    end = time.monotonic() + limit_s
    while time.monotonic() < end:
        if path.exists() and len(path.read_text().splitlines()) >= n:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError(f"fewer than {n} episodes after {limit_s} s")


@pytest.mark.timeout(180)
def test_killed_run_resumes_losing_and_repeating_nothing(tmp_path):
    levels = "0-9"
    proc = _cli_process(tmp_path, levels)
    _wait_for_lines(tmp_path, 2, proc)
    proc.kill()  # no chance to clean up
    proc.wait()
    after_kill = len(records(tmp_path))
    assert 2 <= after_kill < 10

    proc = _cli_process(tmp_path, levels)
    _wait_for_lines(tmp_path, after_kill + 2, proc)
    proc.send_signal(signal.SIGTERM)  # like Ctrl-C: stop, then write the results
    stdout, _ = proc.communicate(timeout=60)
    assert proc.returncode == cli.EXIT_INTERRUPTED and stdout.startswith("interrupted:")
    after_term = len(records(tmp_path))
    with open(tmp_path / "eval_results.csv") as f:
        assert int(next(csv.DictReader(f))["episodes"]) == after_term

    proc = _cli_process(tmp_path, levels)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    assert f"{10 - after_term} episodes run, {after_term} already recorded" in stdout
    lines = (tmp_path / "episodes.jsonl").read_text().splitlines()
    assert sorted(json.loads(line)["level"] for line in lines) == list(range(10))


def test_policy_exception_fails_that_episode_only(tmp_path, capsys):
    rc, out, _ = run_cli(capsys, tmp_path, "--levels", "0-2", policy="RaiseOnStep3Policy")
    assert rc == 0
    recs = by_level(tmp_path)
    err = recs[1]["error"]
    assert err["where"] == "act" and err["type"] == "ZeroDivisionError"
    assert "policy bug on step 3" in err["traceback"] and "Traceback" in err["traceback"]
    assert recs[1]["steps"] == 2 and not recs[1]["success"]
    assert recs[2]["success"] and recs[2]["error"] is None  # the next episode still ran
    assert "policy error (act): ZeroDivisionError" in out


@pytest.mark.parametrize("policy, expected", [("NaNPolicy", "NaN"), ("WrongShapePolicy", "shape (12,)")])
def test_bad_action_fails_the_episode_with_a_clear_reason(tmp_path, capsys, policy, expected):
    rc, out, _ = run_cli(capsys, tmp_path, "--levels", "1-2", policy=policy)
    assert rc == 0
    err = by_level(tmp_path)[1]["error"]
    assert err["where"] == "check_action" and expected in err["reason"]
    assert err["reason"].startswith("invalid action:") and expected in out


def test_a_failed_reset_reports_no_state_of_the_episode_before(tmp_path, capsys):
    levels = f"{RESET_FAIL_LEVEL - 1},{RESET_FAIL_LEVEL}"  # one worker: the same policy plays both
    rc, _, _ = run_cli(capsys, tmp_path, "--levels", levels, "--workers", "1")
    assert rc == 0
    recs = by_level(tmp_path)
    before, failed = recs[RESET_FAIL_LEVEL - 1], recs[RESET_FAIL_LEVEL]
    assert before["behavior_state"] == f"step-{before['steps']}"
    assert failed["error"]["where"] == "env_reset" and "cannot serve" in failed["error"]["message"]
    assert failed["behavior_state"] is None and failed["failure_reason"] is None


def test_simulator_crash_gets_a_fresh_env(tmp_path, capsys):
    levels = f"{CRASH_LEVEL - 1}-{CRASH_LEVEL + 1}"
    rc, _, _ = run_cli(capsys, tmp_path, "--levels", levels, "--workers", "1")
    assert rc == 0
    recs = by_level(tmp_path)
    err = recs[CRASH_LEVEL]["error"]
    assert err["where"] == "env_step" and "fake simulator crashed" in err["traceback"]
    assert recs[CRASH_LEVEL + 1]["error"] is None and recs[CRASH_LEVEL - 1]["success"]


def test_episode_timeout_kills_and_replaces_the_worker(tmp_path, capsys):
    start = time.monotonic()
    rc, out, _ = run_cli(capsys, tmp_path, "--levels", "0-2", "--workers", "1", "--episode-timeout", "1",
                         policy="SlowPolicy")
    assert rc == 0 and time.monotonic() - start < 30
    recs = by_level(tmp_path)
    assert recs[1]["error"]["reason"] == "timeout" and not recs[1]["success"]
    assert 1.0 <= recs[1]["wall_time_s"] < 5
    assert recs[2]["success"] and recs[2]["error"] is None
    assert "timeout" in out


def test_dead_worker_costs_one_episode(tmp_path, capsys):
    rc, _, _ = run_cli(capsys, tmp_path, "--levels", "0-2", "--workers", "1", policy="DieOnLevel1Policy")
    assert rc == 0
    recs = by_level(tmp_path)
    assert "exit code 3" in recs[1]["error"]["reason"]
    assert recs[0]["success"] and recs[2]["success"]


def test_results_files_agree_with_the_episodes(tmp_path, capsys):
    rc, _, _ = run_cli(capsys, tmp_path, "--levels", "0-6,13", policy="FailureReasonPolicy")
    assert rc == 0
    recs = records(tmp_path)
    with open(tmp_path / "eval_results.csv") as f:
        (row,) = list(csv.DictReader(f))
    metrics = json.loads((tmp_path / "average_metrics.json").read_text())[f"{FAKE_ENV}/train"]
    assert int(row["episodes"]) == len(recs) == metrics["episodes"] == 8
    assert float(row["success"]) == pytest.approx(np.mean([r["success"] for r in recs])) == metrics["success"]
    for flag in ("close_enough", "progress"):
        values = [r["flags"][flag] for r in recs if flag in r["flags"]]
        assert float(row[flag]) == pytest.approx(np.mean(values)) == pytest.approx(metrics[flag])
    lo, hi = metrics["success_ci95"]
    assert lo < metrics["success"] < hi


def test_failure_reasons_are_tabled(tmp_path, capsys):
    rc, out, _ = run_cli(capsys, tmp_path, "--levels", "0-3,13", policy="FailureReasonPolicy")
    table = out.split("failure reason")[1]
    assert re.search(r"\b2\s+handle not found", table)
    assert "simulator error (env_step): RuntimeError" in table


def test_placeholder_is_labelled(tmp_path, capsys):
    rc, out, _ = run_cli(capsys, tmp_path, "--levels", "0-1",
                         policy="az_manipulator.policies.baselines:PlaceholderZeroPolicy")
    assert rc == 0 and "PLACEHOLDER (not our result)" in out
    assert all(r["placeholder"] for r in records(tmp_path))
    metrics = json.loads((tmp_path / "average_metrics.json").read_text())
    assert metrics[f"{FAKE_ENV}/train"]["placeholder"] is True


def test_maniskill2_policy_is_accepted(tmp_path, capsys):
    rc, _, _ = run_cli(capsys, tmp_path, "--levels", "0-1", policy="ManiSkill2Policy")
    assert rc == 0
    recs = by_level(tmp_path)
    assert recs[0]["success"] and recs[1]["steps"] == FAKE_MAX_STEPS and recs[1]["error"] is None


def test_config_variant_is_checked_and_passed(tmp_path, capsys):
    variant = tmp_path / "fast.yaml"  # a user's own variant: a YAML file's path
    variant.write_text("gain: 2\n")
    rc, _, _ = run_cli(capsys, tmp_path / "out", "--levels", "0", "--config", str(variant))
    assert rc == 0
    (r,) = records(tmp_path / "out")
    assert r["config"] == str(variant) and r["behavior_state"] == f"config={variant}"
    rc, _, err = run_cli(capsys, tmp_path / "out", "--levels", "0", "--config", "slow")
    assert rc == 2 and "'slow'" in err and "YAML file" in err


def test_packaged_variants_are_known_to_the_evaluator():
    from az_manipulator.evaluation.variants import VariantError, find_variant

    assert find_variant("paper", "OpenCabinetDoor-v0").name == "paper.yaml"
    with pytest.raises(VariantError, match="choose from default, paper"):
        find_variant("fast", "PushChair-v0")


def test_video_per_episode(tmp_path, capsys):
    import imageio.v2 as imageio

    rc, _, _ = run_cli(capsys, tmp_path, "--levels", "0-1", "--record-video")
    assert rc == 0
    for level, r in by_level(tmp_path).items():
        path = tmp_path / "videos" / f"FakeTask-v0_train_{level}.mp4"
        assert r["video"] == str(path) and path.is_file()
        reader = imageio.get_reader(str(path))
        assert reader.count_frames() == r["steps"] + 1  # the reset frame and one a step
        reader.close()


def test_eval_through_the_main_command(tmp_path, capsys):
    from az_manipulator.cli import main

    rc = main(["eval", "--env", FAKE_ENV, "--levels", "0", "--out", str(tmp_path), "--no-progress",
               "--policy", f"{SUPPORT}:AgentZeroPolicy"])
    assert rc == 0 and len(records(tmp_path)) == 1


# ---------------------------------------------------------------------- bad input
BAD_INPUTS = [
    (["--policy", "no_such_module:Policy"], "no_such_module"),
    (["--policy", "user_solution:NoSuchClass"], "NoSuchClass"),
    (["--policy", "nocolon"], "nocolon"),
    (["--policy", f"{SUPPORT}:NoConfigPolicy", "--config", "x"], "config"),
    (["--policy", f"{SUPPORT}:ManiSkill2BadControlPolicy"], "pd_ee_delta_pose"),
    (["--env", "NoSuchEnv-v0"], "NoSuchEnv-v0"),
    (["--env", "no_such_module:Env-v0"], "no_such_module"),
    (["--split", "val"], "val"),
    (["--levels", "5-"], "5-"),
    (["--levels", "9-3"], "9-3"),
    (["--level-list", "/nonexistent/levels.txt"], "/nonexistent/levels.txt"),
    (["--config", "no_such_variant"], "no_such_variant"),
    (["--camera-size", "100"], "100"),
    (["--workers", "0"], "0"),
    (["--backend", "threads"], "threads"),
]


@pytest.mark.parametrize("args, named", BAD_INPUTS, ids=[" ".join(a) for a, _ in BAD_INPUTS])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, named):
    argv = ["--env", FAKE_ENV, "--policy", f"{SUPPORT}:AgentZeroPolicy", "--out", str(tmp_path)]
    rc = cli.main(argv + args)
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert rc == 2 and len(lines) == 1, captured.err
    assert named in lines[0] and "Traceback" not in captured.err
    assert not (tmp_path / "episodes.jsonl").exists()


def test_bad_input_from_the_shell_has_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "az_manipulator.evaluation", "--env", "Nope-v0"],
                          cwd=REPO, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and proc.stderr.strip().count("\n") == 0 and "Nope-v0" in proc.stderr


def test_env_arguments_expand():
    from az_manipulator import TASK_IDS
    from az_manipulator.evaluation.envs import expand_env_args

    assert expand_env_args(["all"]) == list(TASK_IDS)
    assert expand_env_args(["OpenCabinetDoor-v0,PushChair-v0", "PushChair-v0"]) == ["OpenCabinetDoor-v0",
                                                                                   "PushChair-v0"]
