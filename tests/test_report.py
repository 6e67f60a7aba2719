"""The HTML report: builds from evaluation output, opens in headless Chromium cleanly."""
import shutil
import subprocess
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest

from az_manipulator.evaluation.results import EpisodeLog
from az_manipulator.reporting.report import build_report, main as report_main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def write_run(folder: Path, success_rate: float, config: str, with_video: bool = True) -> None:
    rng = np.random.default_rng(int(success_rate * 100))
    log = EpisodeLog(folder)
    (folder / "videos").mkdir(parents=True, exist_ok=True)
    for env in ("OpenCabinetDrawer-v0", "OpenCabinetDoor-v0"):
        for level in range(12):
            ok = bool(rng.random() < success_rate)
            video = None
            if with_video and level < 4:
                video = f"videos/{env}_test_{level}.mp4"
                frames = [np.full((64, 96, 3), 40 * i, np.uint8) for i in range(6)]
                imageio.mimwrite(folder / video, frames, fps=5)
            log.append({"env": env, "split": "test", "level": level, "policy": "user_solution:UserPolicy",
                        "config": config, "placeholder": False, "model_id": f"m{level % 3}", "target_index": 0,
                        "success": ok, "flags": {"open_enough": ok, "open_fraction": 0.95 if ok else 0.3},
                        "steps": 60 if ok else 200, "wall_time_s": 20.0,
                        "act_latency": {"p50_ms": float(rng.uniform(2, 8)), "p99_ms": float(rng.uniform(20, 50)),
                                        "max_ms": 60.0, "n": 200},
                        "behavior_state": "Root > Open > Pull",
                        "failure_reason": None if ok else rng.choice(["Grasp: budget of 30 steps exhausted",
                                                                      "PreGrasp: IK failed"]),
                        "error": None, "video": video})
    log.close()


def chromium_check(index: Path, shot: Path) -> tuple[list[str], np.ndarray]:
    """Console errors and a screenshot of ``index`` in headless Chromium."""
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={shot.parent / 'chrome-profile'}", "--enable-logging=stderr", "--v=0",
           "--window-size=1300,2400", f"--screenshot={shot}", index.resolve().as_uri()]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    errors = [ln for ln in out.stderr.splitlines() if "CONSOLE" in ln and ("ERROR" in ln or "Uncaught" in ln)]
    return errors, imageio.imread(shot)


def test_report_builds_from_small_evaluation_output(tmp_path):
    write_run(tmp_path / "run", 0.7, "default")
    index = build_report([tmp_path / "run"], tmp_path / "report")
    text = index.read_text()
    assert "OpenCabinetDoor-v0" in text and "95 % Wilson" in text
    for png in ("latency.png", "objects_OpenCabinetDrawer-v0_test.png", "failures_OpenCabinetDoor-v0.png"):
        assert (tmp_path / "report" / png).stat().st_size > 2000
    assert list((tmp_path / "report" / "videos").glob("*.mp4"))


def test_two_runs_side_by_side(tmp_path):
    write_run(tmp_path / "paper", 0.4, "paper", with_video=False)
    write_run(tmp_path / "default", 0.9, "default", with_video=False)
    assert report_main([str(tmp_path / "paper"), str(tmp_path / "default"), "--out", str(tmp_path / "cmp")]) == 0
    text = (tmp_path / "cmp" / "index.html").read_text()
    assert "<th>paper</th>" in text and "<th>default</th>" in text


def test_bad_folder_exits_2(tmp_path, capsys):
    assert report_main([str(tmp_path)]) == 2
    assert "episodes.jsonl" in capsys.readouterr().err


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (scripts/setup.sh installs it as root)")
def test_report_opens_in_headless_chromium(tmp_path):
    write_run(tmp_path / "run", 0.6, "default")
    index = build_report([tmp_path / "run"], tmp_path / "report")
    errors, img = chromium_check(index, tmp_path / "shot.png")
    assert errors == []
    assert img.std() > 10  # not a blank page
    # the check itself can fail: a page with a console error is caught
    bad = tmp_path / "bad.html"
    bad.write_text("<html><body><script>console.error('boom'); undefinedFn();</script>x</body></html>")
    errors, _ = chromium_check(bad, tmp_path / "bad.png")
    assert errors
