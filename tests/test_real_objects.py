"""Real PartNet-Mobility models: the development set in ../shared/partnet-dev (skipped when the
folder is absent, as in a user's clone), loaded faithfully in both observation modes."""
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import az_manipulator  # noqa: F401  (registers the tasks)
from az_manipulator.sim.objects.decomposition import decompose_all
from az_manipulator.sim.objects.loading import articulation_bounds, link_world_bounds
from az_manipulator.sim.objects.partnet import DOOR_JOINTS, DRAWER_JOINTS, NoTargetError, read_urdf, require_targets
from az_manipulator.sim.objects.sources import folder_models, mean_train_scale

DEV = Path(__file__).resolve().parents[1].parent / "shared" / "partnet-dev"
needs_dev = pytest.mark.skipif(not DEV.is_dir(), reason=f"no real development set at {DEV}")
NO_TARGET = {"drawer": {"20279", "22692"}, "door": {"101619"}, "bucket": set()}  # the dev set's README
CABINET_ENV = {"drawer": "OpenCabinetDrawer-v0", "door": "OpenCabinetDoor-v0"}
TASK_OF = {"drawer": "OpenCabinetDrawer", "door": "OpenCabinetDoor", "bucket": "MoveBucket"}
FLOOR_TOL = 2e-3  # m: bottom on the floor, centred
LEVELS_IN_VIEW = 3  # start poses tried per model for the camera check
BALL_RADIUS = 0.05  # docs/tasks.md MoveBucket


def _models(kind):
    return [m.name for m in sorted((DEV / kind).iterdir()) if m.is_dir()] if DEV.is_dir() else []


def _valid(kind):
    return [m for m in _models(kind) if m not in NO_TARGET[kind]]


@pytest.fixture(scope="module", autouse=True)
def decomposed():
    """Decompose the whole set once, both cores at a time, before any env loads a model (a
    fresh machine's cache is empty; ``decompose_all`` prints nothing, the env would one by one)."""
    if not DEV.is_dir():
        return
    for kind in ("drawer", "door", "bucket"):
        for m in folder_models(DEV / kind, TASK_OF[kind]):
            if m.model_id in NO_TARGET[kind]:
                continue  # never loaded: their reset fails before the scene is built
            model = read_urdf(m.urdf)
            files = [str(p) for p in _collision_files(model)]
            decompose_all(files, m.scale, workers=2)


def _collision_files(model):
    import xml.etree.ElementTree as ET

    root = ET.parse(model.urdf).getroot()
    return sorted({model.folder / c.find("geometry/mesh").get("filename") for c in root.iter("collision")
                   if c.find("geometry/mesh") is not None})


# ---------------------------------------------------------------------------- without the simulator
@needs_dev
@pytest.mark.parametrize("kind,joints", [("drawer", DRAWER_JOINTS), ("door", DOOR_JOINTS)])
def test_targets_come_from_the_urdf_visual_names(kind, joints):
    for name in _models(kind):
        model = read_urdf(DEV / kind / name)
        if name in NO_TARGET[kind]:
            with pytest.raises(NoTargetError) as err:
                require_targets(model, joints, f"{kind} with a handle")
            text = str(err.value)
            assert name in text and "link_0" in text and "handle" in text  # names the links and visuals it has
        else:
            targets = require_targets(model, joints, kind)
            assert targets and all(any("handle" in v for v in model.visuals[t]) for t in targets)


@needs_dev
def test_folder_models_take_the_original_mean_scale():
    models = folder_models(DEV / "drawer", "OpenCabinetDrawer")
    assert [m.model_id for m in models] == _models("drawer")
    assert all(m.scale == pytest.approx(0.5285, abs=1e-3) for m in models)
    assert folder_models(DEV / "bucket", "MoveBucket")[0].scale == pytest.approx(0.3017, abs=1e-3)
    assert folder_models(DEV / "bucket", "MoveBucket", scale=0.25)[0].scale == 0.25
    assert mean_train_scale("OpenCabinetDoor") == pytest.approx(0.5275, abs=1e-3)


# ---------------------------------------------------------------------------- cabinets in the simulator
def _stands_at_origin(u):
    lo, hi = articulation_bounds(u.cabinet)
    assert abs(lo[2]) < FLOOR_TOL, f"{u.model_id}: bottom at z = {lo[2]:.3f}"
    assert np.all(np.abs((lo[:2] + hi[:2]) / 2) < FLOOR_TOL), f"{u.model_id}: centre at {(lo + hi) / 2}"
    return lo, hi


@needs_dev
@pytest.mark.sim
@pytest.mark.parametrize("kind", ["drawer", "door"])
def test_cabinets_stand_centred_on_the_floor_after_every_reset(kind):
    env = gym.make(CABINET_ENV[kind], obs_mode="agent", objects=str(DEV / kind))
    try:
        for name in _valid(kind):
            for level in (0, 1, 0):  # a second reset of the same model must not sink it
                env.reset(seed=level, options={"model_id": name})
                u = env.unwrapped
                assert u.model_id == name and u.open_fraction() == pytest.approx(0.0, abs=1e-6)
                _stands_at_origin(u)
    finally:
        env.close()


@needs_dev
@pytest.mark.sim
@pytest.mark.parametrize("kind", ["drawer", "door"])
def test_a_model_without_target_fails_its_reset_with_the_reason(kind):
    env = gym.make(CABINET_ENV[kind], obs_mode="agent", objects=str(DEV / kind))
    try:
        for name in NO_TARGET[kind]:
            with pytest.raises(NoTargetError, match=f"model {name} .*has no {kind} with a handle.*Its links"):
                env.reset(seed=0, options={"model_id": name})
        good = _valid(kind)[0]
        env.reset(seed=0, options={"model_id": good})  # the env still works afterwards
        assert env.unwrapped.model_id == good
    finally:
        env.close()


@needs_dev
@pytest.mark.sim
@pytest.mark.parametrize("kind", ["drawer", "door"])
def test_cabinet_targets_are_in_view_and_agree_with_agent_mode(kind):
    """Full-resolution cameras at the start pose: the target link in view at every level, the
    handle at some level (a real knob can be 1-2 pixels at 1.7 m, so a single level may miss
    it), the handle on the front (-x) side; the same targets, limits and bounds as without
    rendering."""
    agent = gym.make(CABINET_ENV[kind], obs_mode="agent", objects=str(DEV / kind))
    cloud = gym.make(CABINET_ENV[kind], obs_mode="pointcloud", objects=str(DEV / kind))
    try:
        for name in _valid(kind):
            handle_points = []
            for level in range(LEVELS_IN_VIEW):
                ua, uc = agent.unwrapped, cloud.unwrapped
                agent.reset(seed=level, options={"model_id": name})
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # models without textures say so
                    obs, _ = cloud.reset(seed=level, options={"model_id": name})
                seg, xyz = obs["pointcloud"]["seg"], obs["pointcloud"]["xyz"]
                assert seg[:, 1].sum() > 0, f"{name} level {level}: no target-link point in view"
                handle_points.append(int(seg[:, 0].sum()))
                lo, hi = _stands_at_origin(uc)
                if seg[:, 0].any():
                    assert xyz[seg[:, 0], 0].mean() < (lo[0] + hi[0]) / 2, f"{name}: handle not on the front (-x)"
                assert ua.target_link_names == uc.target_link_names and ua.target_index == uc.target_index
                assert np.allclose(ua.target_limits, uc.target_limits)
                assert np.allclose(articulation_bounds(ua.cabinet)[0], lo, atol=1e-5)
                assert np.allclose(ua.robot_qpos(), uc.robot_qpos(), atol=1e-6)
            assert max(handle_points) > 0, f"{name}: handle never in view at levels 0-{LEVELS_IN_VIEW - 1}"
    finally:
        agent.close()
        cloud.close()


@pytest.mark.sim
def test_a_model_whose_textures_are_missing_loads_untextured_with_a_warning(tmp_path):
    """Its .mtl files name ../images/texture_0.jpg, as PartNet's do, but images/ is not there:
    SAPIEN's first picture would raise 'cannot make canonical path'."""
    from az_manipulator.sim.objects import splits
    from az_manipulator.sim.objects.export import export_partnet

    folder = tmp_path / "no_images"
    export_partnet(splits.generate(splits.cabinet_models("drawer", "test")[0]), folder)
    for obj in (folder / "textured_objs").glob("*.obj"):
        (obj.parent / f"{obj.stem}.mtl").write_text("newmtl m0\nKd 0.5 0.5 0.5\nmap_Kd ../images/texture_0.jpg\n")
        obj.write_text(f"mtllib {obj.stem}.mtl\nusemtl m0\n" + obj.read_text())
    with pytest.warns(UserWarning, match="texture file.*missing.*untextured"):
        env = gym.make("OpenCabinetDrawer-v0", model_path=str(folder), camera_size=(64, 32))
    try:
        obs, _ = env.reset(seed=0)
        assert np.isfinite(obs["pointcloud"]["rgb"]).all() and obs["pointcloud"]["seg"][:, 1].any()
    finally:
        env.close()


# ---------------------------------------------------------------------------- buckets
@needs_dev
@pytest.mark.sim
def test_real_buckets_are_hollow_and_keep_the_ball_through_a_zero_action_episode():
    env = gym.make("MoveBucket-v0", obs_mode="agent", objects=str(DEV / "bucket"))
    cloud = gym.make("MoveBucket-v0", obs_mode="pointcloud", objects=str(DEV / "bucket"), camera_size=(100, 40))
    try:
        kept = {}
        for name in _valid("bucket"):
            env.reset(seed=0, options={"model_id": name})
            u = env.unwrapped
            _, body_hi = link_world_bounds(u.body_link)
            # the whole ball below the rim (a solid block would carry it on top): the body is hollow
            assert u.ball_in_bucket(), f"{name}: ball not in the bucket after settling"
            ball_top = u.ball_position()[2] + BALL_RADIUS
            assert ball_top < body_hi[2], f"{name}: ball top {ball_top:.3f} m above the rim at {body_hi[2]:.3f} m"
            for _ in range(200):
                _, _, term, trunc, info = env.step(np.zeros(env.action_space.shape))
                if term or trunc:
                    break
            kept[name] = bool(info["ball_in_bucket"])
            # the same level with rendering: the same scene, the same settled ball
            cloud.reset(seed=0, options={"model_id": name})
            env.reset(seed=0, options={"model_id": name})
            uc = cloud.unwrapped
            assert np.allclose(uc.body_bbox[0], u.body_bbox[0], atol=1e-6), name
            # the ball may still roll when settling stops (1 s at most): mm apart, inside both
            assert uc.ball_in_bucket() and u.ball_in_bucket(), name
            assert np.allclose(uc.ball_position(), u.ball_position(), atol=0.02), name
        assert all(kept.values()), f"ball left the bucket: {[k for k, v in kept.items() if not v]}"
    finally:
        env.close()
        cloud.close()
