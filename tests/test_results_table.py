"""scripts/results_table.py: the README's tables from eval folders."""
import importlib.util
import json
from pathlib import Path

SPEC = importlib.util.spec_from_file_location("results_table", Path(__file__).parents[1] / "scripts" / "results_table.py")
results_table = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(results_table)


def record(level, success, config="default", model="door-test-000", reason=None, p99=20.0):
    return {"env": "OpenCabinetDoor-v0", "split": "test", "level": level, "policy": "user_solution:UserPolicy",
            "config": config, "model_id": model, "success": success, "flags": {"success": success},
            "failure_reason": reason, "behavior_state": None, "error": None,
            "act_latency": {"p50_ms": 3.0 + level, "p99_ms": p99, "max_ms": p99, "n": 100}}


def write(folder: Path, records):
    folder.mkdir()
    (folder / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))


def test_tables_count_successes_latency_and_failure_nodes(tmp_path, capsys):
    write(tmp_path / "a", [record(0, True), record(1, False, reason="SwingOpen: handle slipped (after 40 steps)",
                                                     p99=70.0), record(2, True, model="door-test-001")])
    write(tmp_path / "b", [record(0, False, config="paper", reason="in PushDoor: step 9/80")])
    assert results_table.main([str(tmp_path / "a"), str(tmp_path / "b"), "--per-object"]) == 0
    out = capsys.readouterr().out
    assert "| OpenCabinetDoor-v0 | test | default | 3 | 2/3 = 0.667 |" in out
    assert "| 4.0 ms | 70.0 ms |" in out  # median of the episode p50s 3, 4, 5; the worst p99
    assert "| OpenCabinetDoor-v0 | test | default | 1 | SwingOpen (1) |" in out
    assert "| OpenCabinetDoor-v0 | test | paper | 1 | PushDoor (1) |" in out
    assert "door-test-000: 1/2, door-test-001: 1/1" in out


def test_a_folder_without_results_is_a_clear_error(tmp_path, capsys):
    assert results_table.main([str(tmp_path)]) == 2
    assert "no episodes.jsonl" in capsys.readouterr().err
