"""Evaluator fault injection on the fast fake env: a policy that calls os.abort(), one that
sleeps past --episode-timeout, one whose worker is SIGKILLed from outside mid-episode.

Each must cost exactly its episode (level 1), recorded with its reason; every other episode is
recorded as if nothing happened; a rerun into the same folder runs nothing and repeats nothing.
The misbehaving policies live in fault_policies.py.
"""
from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from az_manipulator.evaluation import cli
from fault_policies import FAULT_LEVEL, PID_FILE_VAR
from test_evaluation_support import FAKE_ENV, FAKE_MAX_STEPS

LEVELS = range(5)


def run_eval(capsys, out: Path, policy: str, *extra: str) -> str:
    argv = ["--env", FAKE_ENV, "--out", str(out), "--no-progress", "--levels", f"{LEVELS[0]}-{LEVELS[-1]}",
            "--policy", f"fault_policies:{policy}", *extra]
    rc = cli.main(argv)
    stdout = capsys.readouterr().out
    assert rc == 0, stdout
    return stdout


def records(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]


def assert_only_the_fault_level_failed(out: Path, reason_has: str) -> dict:
    recs = records(out)
    assert sorted(r["level"] for r in recs) == list(LEVELS)  # each exactly once
    by_level = {r["level"]: r for r in recs}
    bad = by_level[FAULT_LEVEL]
    assert not bad["success"] and reason_has in bad["error"]["reason"], bad["error"]
    for level, r in by_level.items():
        if level == FAULT_LEVEL:
            continue
        assert r["error"] is None, r["error"]
        even = level % 2 == 0  # the fake: even levels succeed after 3 + level % 4 steps
        assert r["success"] == even and r["steps"] == (3 + level % 4 if even else FAKE_MAX_STEPS)
    return bad


def assert_rerun_repeats_nothing(capsys, out: Path, policy: str, *extra: str) -> None:
    before = (out / "episodes.jsonl").read_text()
    stdout = run_eval(capsys, out, policy, *extra)
    assert f"0 episodes run, {len(LEVELS)} already recorded" in stdout, stdout
    assert (out / "episodes.jsonl").read_text() == before


@pytest.mark.timeout(120)
@pytest.mark.parametrize("workers", ["1", "2"])
def test_os_abort_costs_its_episode_only(tmp_path, capsys, workers):
    run_eval(capsys, tmp_path, "AbortPolicy", "--workers", workers)
    bad = assert_only_the_fault_level_failed(tmp_path, "killed by SIGABRT")
    assert bad["error"]["type"] == "WorkerDied"
    assert_rerun_repeats_nothing(capsys, tmp_path, "AbortPolicy", "--workers", workers)


@pytest.mark.timeout(120)
def test_sleeping_past_the_episode_timeout_costs_its_episode_only(tmp_path, capsys):
    start = time.monotonic()
    run_eval(capsys, tmp_path, "SleepForeverPolicy", "--workers", "2", "--episode-timeout", "2")
    assert time.monotonic() - start < 60  # not the policy's hour
    bad = assert_only_the_fault_level_failed(tmp_path, "timeout")
    assert bad["error"]["type"] == "Timeout" and 2.0 <= bad["wall_time_s"] < 10
    assert_rerun_repeats_nothing(capsys, tmp_path, "SleepForeverPolicy", "--workers", "2", "--episode-timeout", "2")


@pytest.mark.timeout(120)
def test_sigkill_of_a_worker_mid_episode_costs_its_episode_only(tmp_path, capsys, monkeypatch):
    pid_file = tmp_path / "worker.pid"
    monkeypatch.setenv(PID_FILE_VAR, str(pid_file))
    killed = []

    def kill_when_ready():
        deadline = time.monotonic() + 60
        while not pid_file.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        if pid_file.exists():
            pid = int(pid_file.read_text())
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    watcher = threading.Thread(target=kill_when_ready, daemon=True)
    watcher.start()
    out = tmp_path / "run"
    run_eval(capsys, out, "KilledFromOutsidePolicy", "--workers", "2")
    watcher.join(timeout=5)
    assert killed and killed[0] != os.getpid()
    bad = assert_only_the_fault_level_failed(out, "killed by SIGKILL")
    assert bad["error"]["type"] == "WorkerDied"
    assert_rerun_repeats_nothing(capsys, out, "KilledFromOutsidePolicy", "--workers", "2")
