"""scripts/run_policy.py's per-step trace: the base's shortfall from the last IK solve and the line."""
import importlib.util
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

SPEC = importlib.util.spec_from_file_location("run_policy", Path(__file__).parents[1] / "scripts" / "run_policy.py")
run_policy = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(run_policy)


def joints(x: float, y: float, yaw: float = 0.0, fingers_m: float = 0.0175) -> np.ndarray:
    q = np.zeros(13)
    q[:3] = x, y, yaw
    q[11:13] = fingers_m
    return q


def test_shortfall_is_the_base_distance_to_the_last_solution():
    solved = SimpleNamespace(q=joints(1.0, 2.0))
    assert run_policy.base_shortfall_m(solved, joints(0.97, 2.04)) == pytest.approx(0.05)
    assert run_policy.base_shortfall_m(None, joints(0.0, 0.0)) is None
    assert run_policy.base_shortfall_m(SimpleNamespace(q=None), joints(0.0, 0.0)) is None  # a failed solve


def test_step_line_shows_opening_base_move_fingers_and_shortfall():
    line = run_policy.step_line(97, {"open_fraction": np.float32(0.483)}, joints(-0.831, 1.404, 0.056),
                                joints(-0.857, 1.382, 0.054), SimpleNamespace(q=joints(-0.8, 1.43)), "SwingOpen")
    assert "step  97 open_fraction 0.483" in line
    assert "base (-0.831, +1.404, +0.056)" in line
    assert "moved 3.4 cm" in line  # hypot(0.026, 0.022)
    assert "fingers 35.0 mm" in line
    assert "base short of IK 4.0 cm" in line  # hypot(0.031, 0.026)
    assert line.endswith("SwingOpen")


def test_step_line_without_a_solve_or_a_previous_step():
    line = run_policy.step_line(1, {"dist_to_target": 1.5}, joints(0.0, 0.0), None, None, "FindHandle")
    assert "dist_to_target 1.500" in line and "moved 0.0 cm" in line and "base short of IK -" in line
