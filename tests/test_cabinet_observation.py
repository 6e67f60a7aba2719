"""The challenge observation of the cabinet tasks: format, cameras, masks; every object builds."""
import numpy as np
import pytest
import gymnasium as gym
from scipy.spatial.transform import Rotation

import az_manipulator  # noqa: F401
from az_manipulator.obs_format import check_observation
from az_manipulator.sim.objects import splits
from az_manipulator.sim.objects.export import export_partnet
from az_manipulator.sim.single import only

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def pc_env():
    env = gym.make("OpenCabinetDrawer-v0", split="test")  # the default obs_mode: point cloud
    yield env
    env.close()


def test_default_observation_is_challenge_pointcloud(pc_env):
    obs, info = pc_env.reset(seed=0)
    check_observation(obs, "OpenCabinetDrawer")
    pc = obs["pointcloud"]
    assert set(obs) == {"agent", "pointcloud"} and set(pc) == {"xyz", "rgb", "seg"}
    assert pc["xyz"].shape == (3 * 400 * 160, 3) and pc["xyz"].dtype == np.float32
    assert pc["rgb"].dtype == np.float32 and pc["rgb"].min() >= 0 and pc["rgb"].max() <= 1
    assert pc["seg"].shape == (192000, 3) and pc["seg"].dtype == bool
    assert pc_env.observation_space["pointcloud"]["xyz"].shape == (192000, 3)
    # masks: handle within target link, robot separate
    handle, link, robot = pc["seg"].T
    assert handle.any() and link.any() and robot.any()
    assert not np.any(handle & robot)
    # the ground is at z = 0 and nothing is below it
    assert pc["xyz"][:, 2].min() > -0.01


def test_three_cameras_per_contract(pc_env):
    pc_env.reset(seed=1)
    u = pc_env.unwrapped
    cams = [s.camera._render_cameras[0] for s in u._sensors.values()]
    assert len(cams) == 3
    base_yaw = u.robot_qpos()[2]
    yaws = []
    for cam in cams:
        assert (cam.width, cam.height) == (400, 160)
        assert cam.fovy == pytest.approx(np.pi / 3, abs=1e-5)
        assert cam.near == pytest.approx(0.1) and cam.far == pytest.approx(10.0)
        pose = cam.get_global_pose()
        assert pose.p[2] == pytest.approx(1.5, abs=1e-4)
        fwd = Rotation.from_quat(np.r_[pose.q[1:], pose.q[0]]).apply([1.0, 0, 0])
        assert np.arcsin(-fwd[2]) == pytest.approx(np.pi / 4, abs=1e-4)  # 45 degrees down
        yaws.append((np.arctan2(fwd[1], fwd[0]) - base_yaw + np.pi) % (2 * np.pi) - np.pi)
    assert sorted(np.round(np.degrees(yaws))) == [-120.0, 0.0, 120.0]
    # cameras ride the base, not the height actuator
    a = np.zeros(13, np.float32)
    a[3] = 1.0
    for _ in range(5):
        pc_env.step(a)
    assert u.robot_qpos()[3] > 0.1
    assert cams[0].get_global_pose().p[2] == pytest.approx(1.5, abs=1e-4)


def test_handle_and_link_masks_nonempty_for_every_test_target():
    for env_id, kind in (("OpenCabinetDrawer-v0", "drawer"), ("OpenCabinetDoor-v0", "door")):
        for entry in splits.cabinet_models(kind, "test"):
            env = gym.make(env_id, split="test", model_id=entry.model_id)
            try:
                for link_index in range(entry.num_target_links):
                    env.unwrapped.fixed_link_index = link_index
                    obs, info = env.reset(seed=link_index)
                    counts = obs["pointcloud"]["seg"].sum(0)
                    assert counts[0] > 0 and counts[1] > counts[0], (entry.model_id, link_index, counts)
            finally:
                env.close()


@pytest.mark.parametrize("env_id", ["OpenCabinetDrawer-v0", "OpenCabinetDoor-v0"])
def test_masks_nonempty_at_start_of_test_levels(env_id):
    # The levels the README's evaluation runs (0-29 of the test split); reduced-resolution
    # cameras would lose small handles, so this runs at the contract's 400 x 160.
    env = gym.make(env_id, split="test")
    try:
        for level in range(30):
            obs, info = env.reset(seed=level)
            counts = obs["pointcloud"]["seg"].sum(0)
            assert counts[0] > 0 and counts[1] > 0, (level, info["model_id"], info["target_index"], counts)
    finally:
        env.close()


def test_every_object_builds_and_settles():
    for env_id, kind in (("OpenCabinetDrawer-v0", "drawer"), ("OpenCabinetDoor-v0", "door")):
        for split in ("train", "test"):
            for entry in splits.cabinet_models(kind, split):
                env = gym.make(env_id, split=split, model_id=entry.model_id, obs_mode="agent")
                try:
                    env.reset(seed=0)
                    art = only(env.unwrapped.cabinet)
                    q0 = art.get_qpos().copy()
                    for _ in range(20):
                        env.step(np.zeros(13, np.float32))
                    q1, v1 = art.get_qpos(), art.get_qvel()
                    assert np.all(np.isfinite(q1)), entry.model_id
                    assert np.max(np.abs(q1 - q0)) < 1e-3, (entry.model_id, q1 - q0)
                    assert np.max(np.abs(v1)) < 1e-2, entry.model_id
                finally:
                    env.close()


def _first_with_bars(kind: str, split: str):
    """The first model whose every target has a bar handle (a small knob can show no pixel in the
    tests' reduced camera)."""
    for entry in splits.cabinet_models(kind, split):
        spec = splits.generate(entry)
        if all(spec.meta["handle_styles"][n].endswith("_bar") for n in spec.meta["target_links"]):
            return entry, spec
    raise LookupError(f"no {kind} {split} model with bar handles only")


def test_partnet_folder_loads_like_the_generated_model(tmp_path):
    entry, spec = _first_with_bars("door", "test")
    export_partnet(spec, tmp_path / entry.model_id)
    env = gym.make("OpenCabinetDoor-v0", model_path=str(tmp_path / entry.model_id), camera_size=(200, 80))
    try:
        obs, info = env.reset(seed=0)
        u = env.unwrapped
        assert len(u.target_link_names) == entry.num_target_links
        assert obs["pointcloud"]["seg"][:, 0].any() and obs["pointcloud"]["seg"][:, 1].any()
        lo, hi = u.target_limits
        for _ in range(12):
            u.set_target_qpos(lo + 0.95 * (hi - lo))
            _, _, terminated, _, info = env.step(np.zeros(13, np.float32))
            if terminated:
                break
        assert info["success"]
    finally:
        env.close()
