"""Each figure command writes a non-empty PNG."""
import imageio.v2 as imageio
import numpy as np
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


def test_cabinet_gallery_draws_every_part_and_opens_the_targets(tmp_path):
    from az_manipulator.reporting import cabinet_gallery as G
    from az_manipulator.sim.objects import splits

    entry = splits.cabinet_models("door", "test")[0]
    spec = splits.generate(entry)
    closed, half_open = G.part_faces(spec, {}), G.part_faces(spec, G.opened(spec))
    assert len(closed) == 6 * sum(len(link.parts) for link in spec.links)
    handles = sum(c == G.HANDLE_COLOR for _, c in closed)
    assert handles == 6 * sum("handle" in p.name for link in spec.links for p in link.parts) > 0
    moved = [not np.allclose(a, b) for (a, _), (b, _) in zip(closed, half_open)]
    assert any(moved) and not all(moved)  # the targets swing, the body stays
    out = G.gallery(tmp_path / "cab.png", "test", kinds=("drawer",), per_kind=2)
    assert out.stat().st_size > 10_000
    assert figures.main(["cabinets", "--split", "train", "--out", str(tmp_path / "train.png")]) == 0
