"""Real PartNet-Mobility models: the development set in ../shared/partnet-dev (skipped when the
folder is absent, as in a user's clone), loaded faithfully in both observation modes."""
import json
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
    """Full-resolution cameras at the start pose: target link and handle masks non-empty, the
    handle on the front (-x) side; the same targets, limits and bounds as without rendering."""
    agent = gym.make(CABINET_ENV[kind], obs_mode="agent", objects=str(DEV / kind))
    cloud = gym.make(CABINET_ENV[kind], obs_mode="pointcloud", objects=str(DEV / kind))
    try:
        for name in _valid(kind):
            ua, uc = agent.unwrapped, cloud.unwrapped
            agent.reset(seed=3, options={"model_id": name})
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # models without textures say so
                obs, _ = cloud.reset(seed=3, options={"model_id": name})
            seg, xyz = obs["pointcloud"]["seg"], obs["pointcloud"]["xyz"]
            assert seg[:, 0].sum() > 0, f"{name}: no handle point in view"
            assert seg[:, 1].sum() > 0, f"{name}: no target-link point in view"
            lo, hi = _stands_at_origin(uc)
            assert xyz[seg[:, 0], 0].mean() < (lo[0] + hi[0]) / 2, f"{name}: handle not on the front (-x)"
            assert ua.target_link_names == uc.target_link_names and ua.target_index == uc.target_index
            assert np.allclose(ua.target_limits, uc.target_limits)
            assert np.allclose(articulation_bounds(ua.cabinet)[0], lo, atol=1e-5)
            assert np.allclose(ua.robot_qpos(), uc.robot_qpos(), atol=1e-6)
    finally:
        agent.close()
        cloud.close()


@needs_dev
@pytest.mark.sim
def test_a_model_without_textures_loads_untextured_with_a_warning():
    no_images = [m for m in _valid("drawer") if not (DEV / "drawer" / m / "images").is_dir()]
    if not no_images:
        pytest.skip("every dev drawer has its images/ folder")
    env = gym.make("OpenCabinetDrawer-v0", objects=str(DEV / "drawer"), model_id=no_images[0], camera_size=(100, 40))
    try:
        with pytest.warns(UserWarning, match="texture file"):
            obs, _ = env.reset(seed=0)
        assert np.isfinite(obs["pointcloud"]["rgb"]).all()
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
            body_lo, body_hi = link_world_bounds(u.body_link)
            # settled low in the bucket, well below the rim: the body is hollow
            assert u.ball_in_bucket(), f"{name}: ball not in the bucket after settling"
            height = (u.ball_position()[2] - body_lo[2]) / (body_hi[2] - body_lo[2])
            assert height < 0.5, f"{name}: ball rests at {height:.2f} of the bucket's height"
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
            assert uc.settle_steps == u.settle_steps, name
            assert np.allclose(uc.ball_position(), u.ball_position(), atol=1e-3), name
        assert all(kept.values()), f"ball left the bucket: {[k for k, v in kept.items() if not v]}"
    finally:
        env.close()
        cloud.close()
