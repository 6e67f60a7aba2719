"""Each figure command writes a non-empty PNG."""
import imageio.v2 as imageio
import pytest

from az_manipulator.reporting import figures


@pytest.mark.parametrize("name", sorted(figures.FIXTURE_FIGURES))
def test_fixture_figure_writes_png(name, tmp_path):
    out = tmp_path / f"{name}.png"
    assert figures.main([name, "--out", str(out)]) == 0
    img = imageio.imread(out)
    assert out.stat().st_size > 10_000 and img.shape[0] > 200 and img.std() > 5


def test_render_all_and_bad_fixture(tmp_path, capsys):
    assert figures.main(["all", "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["chair.png", "grasps.png", "handles.png", "rim.png"]
    assert figures.main(["rim", "--fixture", str(tmp_path / "missing.npz"), "--out", str(tmp_path / "x.png")]) == 2
    assert "missing.npz" in capsys.readouterr().err


@pytest.mark.sim
def test_keyframe_strip_of_a_live_episode(tmp_path):
    out = figures.keyframes("OpenCabinetDrawer-v0", 0, tmp_path / "strip.png",
                            "az_manipulator.policies.baselines:ZeroPolicy", camera_size=(100, 40))
    img = imageio.imread(out)
    assert img.shape[1] > 600 and img.std() > 5


def test_render_trees_draws_each_task_policy(tmp_path):
    assert figures.main(["trees", "--config", "paper", "--out", str(tmp_path)]) == 0
    pngs = sorted(p.name for p in tmp_path.glob("tree_*_paper.png"))
    assert pngs == [f"tree_{t}_paper.png" for t in sorted(["MoveBucket", "OpenCabinetDoor", "OpenCabinetDrawer",
                                                             "PushChair"])]
    assert all((tmp_path / p).read_bytes()[:4] == b"\x89PNG" for p in pngs)
