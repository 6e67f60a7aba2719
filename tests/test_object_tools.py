"""--objects on the tools beside eval: ``record``, ``render keyframes`` and ``scripts/bench_env.py``,
on our own models exported in PartNet layout (always) and on the real development set in
../shared/partnet-dev (skipped when the folder is absent, as in a user's clone)."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

import az_manipulator  # noqa: F401  (registers the tasks)
from az_manipulator.sim import recording
from az_manipulator.perception.fixtures import load_fixture
from az_manipulator.sim.recording import CabinetTruth
from az_manipulator.reporting import figures
from az_manipulator.sim.objects import dual_arm_splits, splits
from az_manipulator.sim.objects.chair import generate_chair
from az_manipulator.sim.objects.export import export_partnet
from az_manipulator.sim.objects.partnet import DOOR_JOINTS, DRAWER_JOINTS, NoTargetError, handle_truth, read_urdf

REPO = Path(__file__).resolve().parents[1]
DEV = REPO.parent / "shared" / "partnet-dev"
needs_dev = pytest.mark.skipif(not DEV.is_dir(), reason=f"no real development set at {DEV}")
SMALL_CAMERA = "160x64"  # tests only: the handle still shows, the steps stay cheap
HANDLE_SURFACE_TOL_M = 0.01  # handle-mask points to the true handle surface (median)


class TwoStatePolicy:
    """Agent-only policy (no cameras) whose behaviour changes once: two key frames and the end."""
    obs_mode = "agent"

    def __init__(self, env_name, config=None):
        self.n = 22 if env_name in ("PushChair-v0", "MoveBucket-v0") else 13
        self.t = 0

    @property
    def behavior_state(self):
        return "root > wait" if self.t < 3 else "root > drive"

    def reset(self):
        self.t = 0

    def act(self, obs):
        self.t += 1
        return np.zeros(self.n, np.float32)


def _spec_link_names(spec) -> dict:
    """Spec link -> URDF link as export_partnet names them (moving links link_0.. in spec order)."""
    return {lk.name: f"link_{i - 1}" for i, lk in enumerate(spec.links) if i > 0}


def _export_cabinet(kind: str, root: Path, name: str) -> Path:
    spec = splits.generate(splits.cabinet_models(kind, "train")[0])
    export_partnet(spec, root / name)
    return root / name


def _strip_handles(folder: Path) -> None:
    """Rename the handle visuals: the model has no target of its task any more."""
    urdf = folder / "mobility.urdf"
    urdf.write_text(urdf.read_text().replace('visual name="handle', 'visual name="knob'))


def _handle_points_match_the_truth(path: Path) -> int:
    """Frames whose handle-mask points lie on the recorded handle surface; fails on any that do not."""
    fx = load_fixture(path)
    seen = 0
    for fr in fx.frames:
        pc = fr.obs["pointcloud"]
        pts = pc["xyz"][pc["seg"][:, 0]]
        if len(pts):
            d, _ = cKDTree(fr.truth["handle_surface"]).query(pts)
            assert np.median(d) < HANDLE_SURFACE_TOL_M, (path.name, fr.kind, fr.step, np.median(d))
            seen += 1
    return seen


# ---------------------------------------------------------------------------- URDF truth, no simulator
@pytest.mark.parametrize("kind,joints", [("drawer", DRAWER_JOINTS), ("door", DOOR_JOINTS)])
def test_urdf_handle_truth_equals_the_generators(kind, joints, tmp_path):
    entry = splits.cabinet_models(kind, "train")[0]
    spec = splits.generate(entry)
    export_partnet(spec, tmp_path / entry.model_id)
    model = read_urdf(tmp_path / entry.model_id)
    names = _spec_link_names(spec)
    assert model.handle_targets(joints) == [names[n] for n in spec.meta["target_links"]]
    for link_name in spec.meta["target_links"]:
        parts = spec.link(link_name).parts
        front = next(p for p in parts if p.name in ("drawer_front", "door_panel"))
        for scale in (1.0, 0.5):
            h = handle_truth(model, names[link_name], scale, front_normal=[-1.0, 0.0, 0.0])
            assert h.handle_names == tuple(p.name for p in parts if "handle" in p.name)
            # the generator's truth, as `record` builds it for procedural cabinets
            from_spec = CabinetTruth.from_spec(_FakeEnv(link_name), spec)
            assert h.centroid == pytest.approx(scale * from_spec.centroid_link, abs=1e-6)
            assert h.bounds == pytest.approx(scale * np.array([from_spec.handle_lo_link, from_spec.handle_hi_link]),
                                             abs=1e-6)
            assert h.front_centre == pytest.approx(scale * np.asarray(front.pose.p), abs=1e-6)
            assert h.front_from == front.name
            lo, hi = h.bounds
            assert np.all(h.surface >= lo - 1e-6) and np.all(h.surface <= hi + 1e-6)


class _FakeEnv:
    """Just enough of an env for ``CabinetTruth.from_spec`` (it reads the target link's name)."""

    def __init__(self, link_name):
        self.unwrapped = self
        self.model_id = "fake"
        self.target_link = type("Link", (), {"name": link_name})()


def test_a_link_without_handle_visuals_has_no_handle_truth(tmp_path):
    folder = _export_cabinet("drawer", tmp_path, "m")
    _strip_handles(folder)
    with pytest.raises(NoTargetError, match="link_0 has no visual named 'handle'.*knob"):
        handle_truth(read_urdf(folder), "link_0", 1.0)


@needs_dev
@pytest.mark.parametrize("kind,joints", [("drawer", DRAWER_JOINTS), ("door", DOOR_JOINTS)])
def test_urdf_handle_truth_of_the_dev_cabinets(kind, joints):
    for folder in sorted(p for p in (DEV / kind).iterdir() if p.is_dir()):
        model = read_urdf(folder)
        for link in model.handle_targets(joints):
            # PartNet's link frames sit under the base joint's rpy (pi/2, 0, -pi/2): their +z is the world's -x, the front
            h = handle_truth(model, link, 0.5, front_normal=[0.0, 0.0, 1.0])
            lo, hi = h.bounds
            assert h.handle_names and np.all(hi > lo) and len(h.surface) == 256
            assert np.all(lo - 1e-6 <= h.centroid) and np.all(h.centroid <= hi + 1e-6), folder.name
            assert h.centroid[2] > h.front_centre[2], (folder.name, h.front_from)  # the handle stands proud
            if kind == "drawer":
                assert h.front_from.startswith("drawer_front"), (folder.name, h.front_from)


# ---------------------------------------------------------------------------- the env
@pytest.mark.sim
def test_a_folder_whose_first_drawn_model_has_no_target_still_makes_an_env(tmp_path):
    """ManiSkill's constructor resets at seed 2022, which draws model b of this folder: b must
    fail its own resets, not the env's construction."""
    import gymnasium as gym

    models = tmp_path / "doors"
    _export_cabinet("door", models, "a")
    _strip_handles(_export_cabinet("door", models, "b"))
    env = gym.make("OpenCabinetDoor-v0", obs_mode="agent", objects=str(models), object_scale=1.0)
    try:
        with pytest.raises(NoTargetError, match="model b "):
            env.reset(seed=0, options={"model_id": "b"})
        env.reset(seed=0, options={"model_id": "a"})
        assert env.unwrapped.model_id == "a"
    finally:
        env.close()
    with pytest.raises(NoTargetError, match="model b "):  # asked for by name, it still fails at once
        gym.make("OpenCabinetDoor-v0", obs_mode="agent", objects=str(models), model_id="b")


# ---------------------------------------------------------------------------- record
@pytest.mark.sim
def test_record_a_folder_of_exported_cabinets(tmp_path, capsys):
    models = tmp_path / "cabinets"
    _export_cabinet("door", models, "a")
    _strip_handles(_export_cabinet("door", models, "b"))
    out = tmp_path / "out"
    rc = recording.main(["--tasks", "OpenCabinetDoor", "--objects", str(models), "--object-scale", "1",
                         "--out", str(out), "--camera-size", SMALL_CAMERA])
    assert rc == 0
    log = capsys.readouterr().out
    assert "OpenCabinetDoor b: skipped, model b" in log and "recorded 1 episodes" in log
    (path,) = out.glob("*.npz")
    assert path.name == "OpenCabinetDoor__real-cabinets__a__link0__level0.npz"
    fx = load_fixture(path)
    assert fx.meta["handle_style"] == "real" and fx.meta["hinge_side"] is None
    assert fx.meta["model_id"] == "a" and fx.meta["split"] == "real:cabinets" and fx.meta["scale"] == 1.0
    assert _handle_points_match_the_truth(path) >= 3
    opened = [f.truth["open_fraction"] for f in fx.frames_of("open")]
    assert opened[0] == pytest.approx(0.0, abs=1e-3) and max(opened) > 0.3


@needs_dev
@pytest.mark.sim
def test_record_real_dev_models(tmp_path):
    """A real drawer (its truth from the URDF matches what the cameras see of the handle) and a
    real bucket, whose generic truth needs none of the generator's facts."""
    out = tmp_path / "out"
    assert recording.main(["--tasks", "OpenCabinetDrawer", "--objects", str(DEV / "drawer" / "19179"),
                           "--out", str(out), "--camera-size", SMALL_CAMERA]) == 0
    (drawer,) = out.glob("OpenCabinetDrawer__real-19179__19179__link0__level0.npz")
    assert _handle_points_match_the_truth(drawer) >= 3
    first = load_fixture(drawer).frames[0].truth
    assert first["front_normal"] == pytest.approx([-1.0, 0.0, 0.0], abs=1e-6)  # the loader's -x front
    # the handle stands proud of the front, which is on the cabinet's -x face
    assert first["handle_centroid"][0] < first["front_centre"][0] < 0.0

    assert recording.main(["--tasks", "MoveBucket", "--objects", str(DEV / "bucket" / "100431"),
                           "--out", str(out), "--camera-size", SMALL_CAMERA]) == 0
    fx = load_fixture(out / "MoveBucket__real-100431__100431__level0.npz")
    assert fx.meta["object_meta"] == {} and len(fx.frames) == 4
    for fr in fx.frames:
        assert {"bucket_root_pose", "ball_position", "handle_qpos", "robot_qpos"} <= set(fr.truth)
        assert "rim_height" not in fr.truth  # no generator: no rim facts to claim


@pytest.mark.sim
def test_record_a_chair_without_generator_meta(tmp_path):
    """A chair folder as PartNet ships it: no meta.json of ours, so the chair truth is generic."""
    entry = dual_arm_splits.chair_models("train")[0]
    folder = tmp_path / "chairs" / "c0"
    export_partnet(generate_chair(entry.seed, 1.0), folder)
    (folder / "meta.json").unlink()
    out = tmp_path / "out"
    assert recording.main(["--tasks", "PushChair", "--objects", str(folder.parent), "--out", str(out),
                           "--camera-size", SMALL_CAMERA]) == 0
    fx = load_fixture(out / "PushChair__real-chairs__c0__level0.npz")
    assert fx.meta["object_meta"] == {}
    for fr in fx.frames:
        assert {"chair_root_pose", "chair_centre", "chair_heading", "seat_pose"} <= set(fr.truth)
        assert np.all(np.isfinite(fr.truth["chair_root_pose"]))


def test_record_checks_its_object_options(tmp_path, capsys):
    models = tmp_path / "m"
    _export_cabinet("drawer", models, "a")
    for args, message in (
            (["--objects", "/no/such/folder", "--out", str(tmp_path)], "'procedural', 'maniskill' or a folder"),
            (["--objects", str(tmp_path / "o")], "'procedural', 'maniskill' or a folder"),
            (["--objects", str(models), "--tasks", "OpenCabinetDrawer"], "--out is required with real objects"),
            (["--objects", str(models), "--out", str(tmp_path / "o")], "name the task of its models with --tasks"),
            (["--object-scale", "0.5", "--tasks", "MoveBucket"], "--object-scale applies to real objects"),
            (["--objects", str(models), "--object-scale", "-1"], "expected a positive scale")):
        with pytest.raises(SystemExit) as err:
            recording.main(args)
        assert err.value.code == 2 and message in capsys.readouterr().err, args
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------------- render keyframes
@pytest.fixture()
def titles(monkeypatch):
    """The suptitles the figures set."""
    seen = []
    original = figures.plt.Figure.suptitle
    monkeypatch.setattr(figures.plt.Figure, "suptitle", lambda self, t, **kw: (seen.append(t), original(self, t, **kw))[1])
    return seen


@pytest.mark.sim
def test_keyframes_on_a_folder_default_to_its_first_model(tmp_path, titles):
    models = tmp_path / "drawers"
    _export_cabinet("drawer", models, "m1")
    _export_cabinet("drawer", models, "m0")
    png = tmp_path / "strip.png"
    rc = figures.main(["keyframes", "--env", "OpenCabinetDrawer-v0", "--objects", str(models), "--object-scale", "1",
                       "--policy", f"{__name__}:TwoStatePolicy", "--out", str(png)])
    assert rc == 0 and png.stat().st_size > 10_000
    assert titles == ["OpenCabinetDrawer, level 0: model m0 (real:drawers)"]


@pytest.mark.sim
def test_keyframes_name_bad_models(tmp_path, capsys):
    models = tmp_path / "drawers"
    _export_cabinet("drawer", models, "good")
    _strip_handles(_export_cabinet("drawer", models, "nohandle"))
    base = ["keyframes", "--env", "OpenCabinetDrawer-v0", "--objects", str(models), "--policy",
            f"{__name__}:TwoStatePolicy", "--out", str(tmp_path / "x.png")]
    assert figures.main(base + ["--model", "m9"]) == 2
    assert "--model 'm9' is not a model of real:drawers; valid: ['good', 'nohandle']" in capsys.readouterr().err
    assert figures.main(base + ["--model", "nohandle"]) == 2
    assert "model nohandle" in capsys.readouterr().err and not (tmp_path / "x.png").exists()
    assert figures.main(base[:3] + ["--objects", "maniskill-typo", "--out", str(tmp_path / "x.png")]) == 2
    assert "'procedural', 'maniskill' or a folder" in capsys.readouterr().err


@needs_dev
@pytest.mark.sim
def test_keyframes_on_a_real_door(tmp_path, titles):
    png = tmp_path / "door.png"
    rc = figures.main(["keyframes", "--env", "OpenCabinetDoor-v0", "--objects", str(DEV / "door"), "--model", "11178",
                       "--level", "2", "--policy", f"{__name__}:TwoStatePolicy", "--out", str(png)])
    assert rc == 0 and png.is_file()
    assert titles == ["OpenCabinetDoor, level 2: model 11178 (real:door)"]


# ---------------------------------------------------------------------------- bench_env
@pytest.mark.sim
@pytest.mark.timeout(600)
def test_bench_env_on_a_folder(tmp_path):
    models = tmp_path / "drawers"
    _export_cabinet("drawer", models, "a")
    _strip_handles(_export_cabinet("drawer", models, "b"))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    run = subprocess.run([sys.executable, str(REPO / "scripts" / "bench_env.py"), "--env", "OpenCabinetDrawer-v0",
                          "--objects", str(models), "--object-scale", "1", "--steps", "1"],
                         capture_output=True, text=True, env=env, timeout=540)
    assert run.returncode == 0, run.stderr[-2000:]
    lines = run.stdout.strip().splitlines()
    assert "OpenCabinetDrawer-v0.models: 1 models (left out, no target: b)" in lines
    for name in ("reset_median", "pointcloud_step_median", "state_step_mean"):
        (line,) = [ln for ln in lines if ln.startswith(f"OpenCabinetDrawer-v0.{name}: ")]
        assert float(line.split()[1]) > 0 and line.endswith(" ms")
    assert lines[-1].startswith("summary: ") and lines[-1].endswith("(objects real:drawers)")
