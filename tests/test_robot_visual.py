"""Light robot visual meshes: decimation and cache, the URDFs that use them, the env kwarg and CLI
option, and that the robot's point cloud barely moves against the full meshes."""
from __future__ import annotations

import re

import numpy as np
import pytest
import trimesh

from az_manipulator.sim.robots import light_meshes as LM

# The robot-mask check (issue 14): light and full meshes at the same pose.
MAX_SYMMETRIC_NN_MM = 2.0  # mean nearest-neighbour distance, both ways, averaged
MAX_MASK_PIXEL_CHANGE = 0.02  # pixels in exactly one of the two masks, over the full mask's
CHECK_CAMERA_SIZE = (200, 80)  # half the challenge's 400x160: a crude 100-triangle budget still fails
MIN_ROBOT_PIXELS = 500  # a pose that shows less of the robot would check little (start pose: ~750)


def _sphere(radius=1.0, subdivisions=5):
    return trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)  # 20480 triangles


def _radial_error(mesh, radius):
    return np.abs(np.linalg.norm(mesh.vertices, axis=1) - radius).max()


def test_stl_is_decimated_to_the_budget_and_stays_on_the_surface(tmp_path):
    src = tmp_path / "ball.stl"
    _sphere().export(src)
    out = LM.light_mesh(src, tmp_path / "cache", target_faces=1000)
    light = trimesh.load(out, force="mesh")
    assert out.suffix == ".stl" and 500 <= len(light.faces) <= 1000
    assert _radial_error(light, 1.0) < 0.01  # vertices stay on the unit sphere within 1 %


def test_glb_keeps_each_parts_colour_and_gets_its_share(tmp_path):
    red = trimesh.visual.material.PBRMaterial(baseColorFactor=[255, 0, 0, 255])
    grey = trimesh.visual.material.PBRMaterial(baseColorFactor=[13, 13, 13, 255])
    big, small = _sphere(), _sphere(radius=0.5, subdivisions=4)  # 20480 and 5120 triangles
    small.apply_translation([3, 0, 0])
    big.visual = trimesh.visual.TextureVisuals(material=red)
    small.visual = trimesh.visual.TextureVisuals(material=grey)
    src = tmp_path / "two.glb"
    trimesh.Scene({"big": big, "small": small}).export(src)
    light = trimesh.load(LM.light_mesh(src, tmp_path / "cache", target_faces=1000), force="scene")
    parts = {tuple(g.visual.material.baseColorFactor[:3]): g for g in light.geometry.values()}
    assert set(parts) == {(255, 0, 0), (13, 13, 13)}
    assert len(parts[255, 0, 0].faces) <= 800 and len(parts[13, 13, 13].faces) <= 200  # 4:1 like the source
    assert len(parts[255, 0, 0].faces) > len(parts[13, 13, 13].faces)
    assert _radial_error(parts[255, 0, 0], 1.0) < 0.02
    assert len(parts[255, 0, 0].vertex_normals) == len(parts[255, 0, 0].vertices)


def test_cache_is_keyed_by_content_and_budget(tmp_path):
    src, cache = tmp_path / "ball.stl", tmp_path / "cache"
    _sphere().export(src)
    first = LM.light_mesh(src, cache, 1000)
    stamp = first.stat().st_mtime_ns
    assert LM.light_mesh(src, cache, 1000) == first and first.stat().st_mtime_ns == stamp  # not made again
    assert LM.light_mesh(src, cache, 500) != first  # another budget, another file
    _sphere(radius=2.0).export(src)  # same name, new content
    assert LM.light_mesh(src, cache, 1000) != first


def test_small_meshes_are_kept_as_they_are(tmp_path):
    src = tmp_path / "small.stl"
    _sphere(subdivisions=2).export(src)  # 320 triangles
    assert LM.light_mesh(src, tmp_path / "cache", 1000).read_bytes() == src.read_bytes()


def test_bad_mesh_inputs_are_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match=r"\.glb or \.stl.*ball\.obj"):
        LM.light_mesh(tmp_path / "ball.obj", tmp_path)
    with pytest.raises(ValueError, match="at least 4, got 2"):
        LM.light_mesh(tmp_path / "ball.stl", tmp_path, target_faces=2)


def _meshes(urdf_text: str, tag: str) -> list[str]:
    blocks = re.findall(rf"<{tag}\b.*?</{tag}>", urdf_text, flags=re.DOTALL)
    return [f for b in blocks for f in re.findall(r'filename="([^"]+)"', b)]


def _triangles(paths) -> int:
    return sum(len(g.faces) for p in paths for g in trimesh.load(p, force="scene").geometry.values())


@pytest.mark.parametrize("arms", ["single", "dual"])
def test_light_urdf_swaps_visual_meshes_only(arms, tmp_path, monkeypatch):
    from az_manipulator.sim.robots.urdf import robot_urdf

    full = robot_urdf(arms, "full").read_text()
    monkeypatch.setenv("AZ_MANIPULATOR_CACHE", str(tmp_path))  # a fresh machine: nothing cached
    light_path = robot_urdf(arms, "light")
    assert light_path.is_relative_to(tmp_path)
    light = light_path.read_text()
    assert _meshes(light, "collision") == _meshes(full, "collision")
    lv, fv = _meshes(light, "visual"), _meshes(full, "visual")
    assert len(lv) == len(fv) and all(p.startswith(str(tmp_path)) for p in lv)
    assert _triangles(lv) < 0.1 * _triangles(fv)  # 270k triangles for one arm today
    assert robot_urdf(arms, "light") == light_path  # cached


def test_robot_visual_values_are_checked_with_a_clear_error():
    import gymnasium as gym

    import az_manipulator  # noqa: F401
    from az_manipulator.evaluation.envs import ROBOT_VISUALS
    from az_manipulator.sim.robots.urdf import ROBOT_VISUALS as SIM_ROBOT_VISUALS

    assert ROBOT_VISUALS == SIM_ROBOT_VISUALS
    with pytest.raises(ValueError, match=r"robot_visual must be one of \('light', 'full'\), got 'medium'"):
        gym.make("OpenCabinetDrawer-v0", robot_visual="medium")


def test_cli_robot_visual_option(capsys):
    from az_manipulator.evaluation import cli

    args = cli.build_parser().parse_args(["--env", "all", "--robot-visual", "full"])
    assert args.robot_visual == "full"
    assert cli.build_parser().parse_args(["--env", "all"]).robot_visual is None  # the task's default
    assert cli.main(["--env", "all", "--robot-visual", "medium"]) == cli.EXIT_BAD_INPUT
    assert "--robot-visual: invalid choice: 'medium' (choose from 'light', 'full')" in capsys.readouterr().err


# ---------------------------------------------------------------------------- simulator
def _robot_points(env, qpos):
    env.unwrapped._set_robot_qpos(qpos)
    pc = env.unwrapped.get_obs()["pointcloud"]
    mask = pc["seg"][:, -1]  # the robot is every task's last mask
    return pc["xyz"], mask


def _symmetric_mean_nn(a, b):
    from scipy.spatial import cKDTree

    return (cKDTree(b).query(a)[0].mean() + cKDTree(a).query(b)[0].mean()) / 2


# Arms swung out to the side so that the cameras see them (and the base, column and body).
SIDE_POSE = {"panda_joint1": 0.8, "panda_joint2": 0.8, "panda_joint4": -1.0, "panda_joint6": 2.0}


@pytest.mark.sim
@pytest.mark.timeout(240)
@pytest.mark.parametrize("env_id", ["OpenCabinetDrawer-v0", "PushChair-v0"])  # one and two arms
def test_light_robot_point_cloud_matches_the_full_one(env_id):
    import gymnasium as gym

    import az_manipulator  # noqa: F401

    envs = {vis: gym.make(env_id, split="test", robot_visual=vis, camera_size=CHECK_CAMERA_SIZE)
            for vis in ("full", "light")}
    try:
        for env in envs.values():
            env.reset(seed=0)
        start = envs["full"].unwrapped.robot_qpos()
        names = envs["full"].unwrapped.agent.joint_names
        side = start.copy()
        for i, name in enumerate(names):
            for joint, value in SIDE_POSE.items():
                if name.endswith(joint):
                    side[i] = value * (-1 if name.startswith("left") and joint == "panda_joint1" else 1)
        for pose in (start, side):
            (xf, mf), (xl, ml) = (_robot_points(envs[v], pose) for v in ("full", "light"))
            assert mf.sum() >= MIN_ROBOT_PIXELS
            nn_mm = 1e3 * _symmetric_mean_nn(xf[mf], xl[ml])
            changed = (mf ^ ml).sum() / mf.sum()
            assert nn_mm <= MAX_SYMMETRIC_NN_MM, f"{env_id}: robot points {nn_mm:.2f} mm apart"
            assert changed <= MAX_MASK_PIXEL_CHANGE, f"{env_id}: robot mask {changed:.1%} of its pixels changed"
    finally:
        for env in envs.values():
            env.close()


@pytest.mark.sim
@pytest.mark.timeout(120)
def test_agent_obs_env_renders_the_third_person_camera():
    import gymnasium as gym

    import az_manipulator  # noqa: F401

    env = gym.make("OpenCabinetDrawer-v0", split="test", obs_mode="agent", render_mode="rgb_array")
    try:
        obs, _ = env.reset(seed=0)
        assert set(obs) == {"agent"}
        frame = np.asarray(env.render())
    finally:
        env.close()
    assert frame.shape[-3:] == (384, 512, 3) and frame.std() > 1


def test_render_false_with_a_render_mode_is_refused():
    import gymnasium as gym

    import az_manipulator  # noqa: F401

    with pytest.raises(ValueError, match="render=False cannot serve render_mode='rgb_array'"):
        gym.make("OpenCabinetDrawer-v0", obs_mode="agent", render=False, render_mode="rgb_array")
