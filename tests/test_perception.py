"""Perception unit tests: synthetic geometry, bad input (hypothesis), the sim-free boundary.

The cabinet handle, grasps and opening are the cabinet policies' own perception
(:mod:`az_manipulator.policies.cabinet.perception`, ``.opening``). No simulator here; the
accuracy tests on recorded fixtures are in test_perception_fixtures.py.
"""
import ast
import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from az_manipulator.obs_format import ObservationError, agent_layout
from az_manipulator.perception import PerceptionConfig, default_config, fit_plane, split_observation, voxel_downsample
from az_manipulator.perception.cloud import largest_cluster, valid_points
from az_manipulator.perception.fixtures import Frame, load_fixture, save_fixture
from az_manipulator.perception.planes import Plane
from az_manipulator.policies.cabinet import opening as O
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.perception import (PointAccumulator, estimate_handle, grasp_candidates,
                                                        grasp_rotation, target_points)
from az_manipulator.policies.bucket.perception import estimate_rim
from az_manipulator.policies.chair.perception import estimate_chair_frame

PACKAGE_DIR = Path(__file__).resolve().parents[1] / "az_manipulator"
PERCEPTION_DIRS = (PACKAGE_DIR / "perception", PACKAGE_DIR / "policies" / "cabinet")
CFG = default_config()
CAB = CabinetPolicyConfig.load("OpenCabinetDrawer", "default")  # the handle and grasp parameters
HYP = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# --------------------------------------------------------------------------------------------
# Synthetic geometry
# --------------------------------------------------------------------------------------------
def _visible(points, normals, viewpoint):
    """Back-face culling: points whose outward normal faces the viewpoint."""
    return points[np.sum(normals * (viewpoint - points), axis=1) > 0]


def _cylinder(rng, centre, axis, radius, length, n):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    a = np.cross(axis, [0.3, 0.5, 0.7])
    a /= np.linalg.norm(a)
    b = np.cross(axis, a)
    t = rng.uniform(-length / 2, length / 2, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    normals = np.outer(np.cos(phi), a) + np.outer(np.sin(phi), b)
    return np.asarray(centre) + np.outer(t, axis) + radius * normals, normals


def bar_handle_scene(rng, vertical: bool, viewpoint=np.array([-1.0, 0.2, 1.5])):
    """A drawer front at x = 0 facing -x and a round bar 4 cm in front of it, 15 cm long."""
    centre = np.array([-0.04 - 0.008, 0.0, 0.6])
    axis = [0, 0, 1] if vertical else [0, 1, 0]
    p, n = _cylinder(rng, centre, axis, 0.008, 0.15, 6000)
    handle = _visible(p, n, viewpoint)
    yz = rng.uniform([-0.3, 0.4], [0.3, 0.8], size=(3000, 2))
    front = np.column_stack([np.zeros(len(yz)), yz])
    return handle, front, centre


def synthetic_chair(rng, yaw: float, centre_xy, viewpoint):
    """Boxes for the backrest, seat and a star base; the seat faces local +x."""
    def box(lo, hi, n):
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        faces = []
        for k in range(3):
            for side, val in ((-1, lo[k]), (1, hi[k])):
                q = rng.uniform(lo, hi, size=(n, 3))
                q[:, k] = val
                nn = np.zeros((n, 3))
                nn[:, k] = side
                faces.append((q, nn))
        return np.concatenate([f[0] for f in faces]), np.concatenate([f[1] for f in faces])

    parts = [box([-0.36, -0.25, 0.6], [-0.30, 0.25, 1.2], 600),  # backrest
             box([-0.25, -0.25, 0.45], [0.25, 0.25, 0.5], 600)]  # seat
    for k in range(5):  # spokes to radius 0.35
        a = 2 * np.pi * k / 5
        p, n = box([0.0, -0.02, 0.05], [0.35, 0.02, 0.09], 150)
        rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        parts.append((p @ rot.T, n @ rot.T))
    p = np.concatenate([q for q, _ in parts])
    n = np.concatenate([m for _, m in parts])
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    p = p @ rot.T + [centre_xy[0], centre_xy[1], 0]
    n = n @ rot.T
    return _visible(p, n, viewpoint)


def synthetic_bucket(rng, rim_thickness: float, height=0.3, r_in=0.14, viewpoint=np.array([-1.0, 0.0, 1.5])):
    """Open bucket at the origin: walls, a flat rim annulus on top, a wire handle arching above."""
    r_out = r_in + rim_thickness
    pts, nrm = [], []
    phi = rng.uniform(0, 2 * np.pi, 8000)
    z = rng.uniform(0.0, height, 8000)
    ring = np.column_stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)])
    pts += [ring * r_out + np.outer(z, [0, 0, 1]), ring * r_in + np.outer(z, [0, 0, 1])]
    nrm += [ring, -ring]
    r = np.sqrt(rng.uniform(r_in ** 2, r_out ** 2, 6000))
    phi = rng.uniform(0, 2 * np.pi, 6000)
    pts.append(np.column_stack([r * np.cos(phi), r * np.sin(phi), np.full_like(r, height)]))
    nrm.append(np.tile([0, 0, 1.0], (6000, 1)))
    p = _visible(np.concatenate(pts), np.concatenate(nrm), viewpoint)
    t = rng.uniform(0, np.pi, 400)  # the handle: a thin arc up to 12 cm above the rim
    wire = np.column_stack([np.zeros_like(t), (r_out + 0.01) * np.cos(t), height - 0.03 + 0.15 * np.sin(t)])
    return np.concatenate([p, wire + rng.normal(0, 0.002, wire.shape)])


def make_obs(task: str, xyz, seg, arms=None):
    arms = arms or ("single" if "Cabinet" in task else "dual")
    n = len(xyz)
    seg = np.asarray(seg, bool)
    return {"agent": np.zeros(agent_layout(arms)["_size"].stop, np.float32),
            "pointcloud": {"xyz": np.asarray(xyz, np.float32), "rgb": np.zeros((n, 3), np.float32),
                           "seg": seg.reshape(n, -1) if seg.ndim == 1 else seg}}


# --------------------------------------------------------------------------------------------
# The boundary and the config
# --------------------------------------------------------------------------------------------
def test_perception_never_imports_the_simulator():
    code = ("import sys\n"
            "import az_manipulator.perception as P\n"
            "import az_manipulator.perception.fixtures\n"
            "import numpy as np\n"
            "from az_manipulator.policies.cabinet import perception as H\n"
            "from az_manipulator.policies.cabinet.config import CabinetPolicyConfig\n"
            "cfg = CabinetPolicyConfig.load('OpenCabinetDrawer')\n"
            "pts = np.random.rand(60, 3) * 0.05 + [0, 0, 0.5]\n"
            "est = H.estimate_handle(pts, pts + [0.05, 0, 0], 1, cfg.handle)\n"
            "H.grasp_candidates(est, pts, cfg.grasp, cfg.handle.round_ratio)\n"
            "bad = [m for m in sys.modules if m.split('.')[0] in ('mani_skill', 'sapien')]\n"
            "assert not bad, bad\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr


def test_perception_sources_name_no_simulator_module():
    for path in (p for d in PERCEPTION_DIRS for p in d.glob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
                if node.level and node.module and node.module.startswith("sim"):
                    names.append("sapien")  # relative import of the sim package
            for name in names:
                assert name.split(".")[0] not in ("mani_skill", "sapien"), (path.name, name)
                assert "az_manipulator.sim" not in name, (path.name, name)


def test_config_loads_every_section_and_refuses_typos(tmp_path):
    cfg = PerceptionConfig.load()
    assert cfg.cloud.ground_z_m > 0 and cfg.rim.min_points > 0 and cfg.chair.min_points > 0
    bad = tmp_path / "p.yaml"
    bad.write_text((Path(__file__).resolve().parents[1] / "az_manipulator" / "configs" / "perception.yaml").read_text()
                   .replace("ground_z_m", "groundz_m"))
    with pytest.raises(ValueError, match="unknown keys"):
        PerceptionConfig.load(str(bad))


# --------------------------------------------------------------------------------------------
# Clouds
# --------------------------------------------------------------------------------------------
def test_split_observation_drops_floor_and_bad_points_and_names_masks():
    xyz = np.array([[0, 0, 0.0], [0, 0, 0.5], [np.nan, 0, 1], [0, 0, np.inf], [1, 1, 1], [1e9, 0, 1]])
    seg = np.zeros((6, 3), bool)
    seg[1, 0] = seg[1, 1] = True
    seg[4, 2] = True
    cloud = split_observation(make_obs("OpenCabinetDrawer", xyz, seg), "OpenCabinetDrawer")
    assert len(cloud) == 2
    assert cloud.points("handle").tolist() == [[0, 0, 0.5]]
    assert cloud.points("robot").tolist() == [[1, 1, 1]]
    assert len(cloud.without("robot")) == 1
    with pytest.raises(KeyError):
        cloud.mask("bucket")


@pytest.mark.parametrize("mutate", [
    lambda o: o.pop("pointcloud"),
    lambda o: o.pop("agent"),
    lambda o: o["pointcloud"].pop("seg"),
    lambda o: o["pointcloud"].__setitem__("seg", np.zeros((5, 2), bool)),
    lambda o: o["pointcloud"].__setitem__("xyz", np.zeros((5, 2), np.float32)),
    lambda o: o.__setitem__("agent", np.zeros(7, np.float32)),
    lambda o: o["pointcloud"].__setitem__("xyz", 3.0),
])
def test_malformed_observation_raises_observation_error(mutate):
    obs = make_obs("OpenCabinetDoor", np.zeros((5, 3)), np.zeros((5, 3), bool))
    mutate(obs)
    with pytest.raises(ObservationError):
        split_observation(obs, "OpenCabinetDoor")


def test_not_a_dict_and_unknown_task_raise_observation_error():
    with pytest.raises(ObservationError):
        split_observation([1, 2], "PushChair")
    with pytest.raises(ObservationError):
        split_observation(make_obs("PushChair", np.zeros((3, 3)), np.zeros((3, 1))), "PushTable")


def test_voxel_downsample_one_point_per_voxel_and_mean():
    p = np.array([[0.001, 0.001, 0.001], [0.002, 0.002, 0.002], [0.5, 0.5, 0.5]])
    out = voxel_downsample(p, 0.01)
    assert out.shape == (2, 3)
    assert np.allclose(out[0], [0.0015] * 3) and np.allclose(out[1], [0.5] * 3)
    assert voxel_downsample(np.zeros((0, 3)), 0.01).shape == (0, 3)


def test_largest_cluster_separates_two_blobs():
    rng = np.random.default_rng(0)
    a = rng.normal([0, 0, 0.5], 0.05, (300, 3))
    b = rng.normal([2, 0, 0.5], 0.05, (100, 3))
    keep = largest_cluster(np.concatenate([a, b]), 0.05)
    assert keep[:300].all() and not keep[300:].any()


@HYP
@given(arrays(np.float64, st.tuples(st.integers(0, 200), st.just(3)),
              elements=st.one_of(st.floats(-5, 5), st.sampled_from([np.nan, np.inf, -np.inf]))),
       st.integers(0, 2 ** 31 - 1))
def test_split_observation_on_random_clouds_never_fails(xyz, seed):
    rng = np.random.default_rng(seed)
    seg = rng.random((len(xyz), 3)) < 0.3
    cloud = split_observation(make_obs("OpenCabinetDrawer", xyz, seg), "OpenCabinetDrawer")
    assert np.all(np.isfinite(cloud.xyz)) and np.all(cloud.xyz[:, 2] > CFG.cloud.ground_z_m)
    assert all(len(m) == len(cloud) for m in cloud.masks.values())
    assert valid_points(cloud.xyz).all()


# --------------------------------------------------------------------------------------------
# Handles and grasps (the cabinet policies' perception)
# --------------------------------------------------------------------------------------------
def _estimate(handle, front, steps_seen=1):
    return estimate_handle(np.asarray(handle, float), np.asarray(front, float), steps_seen, CAB.handle)


def _grasps(est, handle, sampler="axis_aligned"):
    """The candidates of ``sampler`` (the antipodal sampler's own tests: tests/test_grasp_sampler.py)."""
    cfg = dataclasses.replace(CAB.grasp, sampler=sampler)
    return grasp_candidates(est, np.asarray(handle, float), cfg, CAB.handle.round_ratio)


@pytest.mark.parametrize("vertical", [False, True])
def test_bar_handle_centroid_shape_and_grasps(vertical):
    rng = np.random.default_rng(1)
    handle, front, centre = bar_handle_scene(rng, vertical)
    est = _estimate(handle, front)
    assert est.ready and est.n_points == len(handle)
    assert est.shape(CAB.handle.round_ratio) == ("vertical" if vertical else "horizontal")
    assert np.linalg.norm(est.centroid[1:] - centre[1:]) < 0.005  # in the front plane
    assert est.front_x_m == pytest.approx(centre[0] - 0.008, abs=0.002)  # the bar's seen front
    assert est.face_x_m == pytest.approx(0.0, abs=1e-9) and est.depth_m > 0
    grasps = _grasps(est, handle)
    assert 0 < len(grasps) <= CAB.grasp.max_candidates
    best = grasps[0]
    assert np.allclose(best.approach_axis, [1, 0, 0])  # into the front
    expected_closing = [0, 0, 1] if not vertical else [0, 1, 0]  # across the bar
    assert abs(best.closing_axis @ expected_closing) == pytest.approx(1.0)
    assert np.linalg.norm(best.position[1:] - centre[1:]) < 0.01
    # hook: the TCP behind the bar, kept the clearance off the face
    assert est.front_x_m < best.position[0] <= est.face_x_m - CAB.grasp.face_clearance_m + 1e-9
    assert all(a.score <= b.score for a, b in zip(grasps, grasps[1:]))
    R = grasp_rotation(best.approach_axis, best.closing_axis, None)
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0
    assert np.allclose(R[:, 2], best.approach_axis) and abs(R[:, 1] @ best.closing_axis) == pytest.approx(1.0)


def grip_on_a_mount(rng, mount_front_x: float, mount_y=(-0.022, 0.011)):
    """A refrigerator's handle as the real model shows it: a vertical grip 22 mm wide, 44 mm deep
    and 16 cm long (z 0.35-0.51) on a flush mount strip up to z 0.81, the strip wider on one
    side of the grip (y ``mount_y``) and its front at ``mount_front_x`` (the face at x = 0)."""
    grip = np.column_stack([rng.uniform(-0.044, -0.011, 3000), rng.uniform(-0.011, 0.011, 3000),
                            rng.uniform(0.35, 0.51, 3000)])
    mount = np.column_stack([rng.uniform(mount_front_x, 0.0, 3000), rng.uniform(*mount_y, 3000),
                             rng.uniform(0.35, 0.81, 3000)])
    front = np.column_stack([np.zeros(3000), rng.uniform(-0.3, 0.3, 3000), rng.uniform(0.2, 0.9, 3000)])
    return np.vstack([grip, mount]), front


def test_grasps_lie_on_a_grip_not_on_its_flush_mount():
    rng = np.random.default_rng(7)
    handle, front = grip_on_a_mount(rng, mount_front_x=-0.0005)
    est = _estimate(handle, front)
    assert est.extent_z_m > 0.4  # the mask: grip and mount, 46 cm tall
    grasps = _grasps(est, handle)
    best = grasps[0]
    assert 0.35 + 0.02 < best.position[2] < 0.51 - 0.02  # on the grip, not the middle of the mask (0.58)
    assert all(0.35 <= g.position[2] <= 0.51 for g in grasps)
    assert best.position[1] == pytest.approx(0.0, abs=0.003)  # across the grip alone
    assert best.position[0] == pytest.approx(est.face_x_m - CAB.grasp.face_clearance_m, abs=0.001)
    # The seed's placement (grip_standoff_m off) centres them on the whole mask.
    seed = grasp_candidates(est, handle, dataclasses.replace(CAB.grasp, grip_standoff_m=None), CAB.handle.round_ratio)
    assert seed[0].position[2] > 0.51


def test_fingertips_stop_short_of_a_mount_reaching_out_beside_the_grip():
    rng = np.random.default_rng(8)
    handle, front = grip_on_a_mount(rng, mount_front_x=-0.006)  # the strip 6 mm proud, wider than the grip
    est = _estimate(handle, front)
    best = _grasps(est, handle)[0]
    assert best.position[0] == pytest.approx(-0.006 - CAB.grasp.face_clearance_m, abs=0.0015)
    # The same strip only behind the grip (no wider): the face is the limit.
    handle, front = grip_on_a_mount(rng, mount_front_x=-0.006, mount_y=(-0.009, 0.009))
    est = _estimate(handle, front)
    assert _grasps(est, handle)[0].position[0] == pytest.approx(est.face_x_m - CAB.grasp.face_clearance_m, abs=1e-9)


def test_grasp_rotation_keeps_the_roll_nearer_the_hand():
    R = grasp_rotation(np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), None)
    flipped = np.column_stack([-R[:, 0], -R[:, 1], R[:, 2]])
    assert np.allclose(grasp_rotation(np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), flipped), flipped)


def test_knob_is_round_and_gets_grasps_both_ways():
    rng = np.random.default_rng(2)
    d = rng.normal(size=(3000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    centre = np.array([-0.05, 0.0, 0.7])
    knob = _visible(centre + 0.015 * d, d, np.array([-1.0, 0.0, 1.4]))
    front = np.column_stack([np.zeros(2000), rng.uniform(-0.3, 0.3, 2000), rng.uniform(0.5, 0.9, 2000)])
    est = _estimate(knob, front)
    assert est.is_round(CAB.handle.round_ratio) and est.shape(CAB.handle.round_ratio) == "knob"
    assert np.linalg.norm(est.centroid[1:] - centre[1:]) < 0.005
    closings = {tuple(np.round(g.closing_axis).astype(int)) for g in _grasps(est, knob)}
    assert closings == {(0, 1, 0), (0, 0, 1)}
    first = _grasps(est, knob)[0].closing_axis  # the configured knob closing first (drawer: vertical)
    assert np.allclose(first, [0, 0, 1] if CAB.grasp.knob_closing == "vertical" else [0, 1, 0])


def test_handle_ready_after_50_points_or_10_steps():
    acc = PointAccumulator(CAB.handle.voxel_m, CAB.handle.max_points)
    few = np.array([[0.0, 0.01 * k, 0.5] for k in range(6)])
    for step in range(1, 10):
        acc.add(few)
        est = _estimate(acc.points, np.zeros((0, 3)), acc.steps_seen)
        assert est is not None and not est.ready, step  # 6 distinct points, fewer than 10 steps
    acc.add(few)
    assert _estimate(acc.points, np.zeros((0, 3)), acc.steps_seen).ready  # the 10th step
    acc.reset()
    assert len(acc) == 0 and acc.steps_seen == 0
    grid = np.stack(np.meshgrid(np.arange(10) * 0.01, np.arange(6) * 0.01, [0.5]), -1).reshape(-1, 3)
    acc.add(grid)
    assert _estimate(acc.points, np.zeros((0, 3)), acc.steps_seen).ready  # 60 points at once


def test_accumulator_merges_on_a_voxel_grid_and_drops_the_oldest():
    acc = PointAccumulator(0.002, 300)
    p = np.random.default_rng(3).uniform(0, 0.1, (200, 3))
    acc.add(p)
    n1 = len(acc)
    acc.add(p)
    assert len(acc) == n1 and acc.steps_seen == 2  # a still camera adds nothing
    acc.add(np.zeros((0, 3)))
    assert acc.steps_seen == 2  # an empty view is not a step in view
    acc.add(p + 0.5)  # 200 new points on top of 200: the cap keeps the newest 300
    assert len(acc) == 300
    assert (acc.points[-200:] >= 0.5).all() and (acc.points[:100] <= 0.1).all()


def test_target_points_drop_bad_rows_and_split_the_masks():
    xyz = np.array([[0, 0, 0.5], [np.nan, 0, 0.5], [0.1, 0, 0.5], [0, np.inf, 0.5], [9, 9, 9]], np.float32)
    seg = np.array([[1, 1, 0], [1, 1, 0], [0, 1, 0], [0, 1, 0], [0, 0, 1]], bool)
    handle, link = target_points({"xyz": xyz, "seg": seg}, 0, 1)
    assert handle.tolist() == [[0, 0, 0.5]] and np.allclose(link, [[0.1, 0, 0.5]])
    assert _estimate(np.zeros((0, 3)), link) is None
    est = _estimate(handle, np.zeros((0, 3)))  # no link points: the face is the handle's rear
    assert est.face_x_m >= est.front_x_m


@HYP
@given(st.integers(0, 2 ** 31 - 1), st.integers(1, 120), st.floats(0.001, 0.3),
       st.sampled_from(["axis_aligned", "antipodal"]))
def test_handle_and_grasps_on_random_clouds(seed, n, spread, sampler):
    rng = np.random.default_rng(seed)
    pts = rng.normal([0, 0, 0.5], spread, (n, 3))
    surf = rng.normal([0.05, 0, 0.5], spread, (rng.integers(0, 100), 3))
    est = _estimate(pts, surf)
    assert np.all(np.isfinite(est.centroid)) and est.front_x_m <= est.face_x_m
    assert est.extent_y_m >= 0 and est.extent_z_m >= 0
    grasps = _grasps(est, pts, sampler)
    assert len(grasps) <= CAB.grasp.max_candidates
    for g in grasps:
        assert np.all(np.isfinite(g.position)) and abs(np.linalg.norm(g.closing_axis) - 1) < 1e-9
        assert abs(g.closing_axis @ g.approach_axis) < 1e-9  # the fingers close square to the approach
        assert g.approach_axis[0] >= np.cos(CAB.grasp.antipodal.max_tilt_rad) - 1e-9  # into the front
        # behind the seen front of the part it closes on, kept off the face unless the part is deeper
        upper = max(est.face_x_m - CAB.grasp.face_clearance_m, pts[:, 0].max())
        lower = pts[:, 0].min() - (CAB.grasp.max_opening_m * np.sin(CAB.grasp.antipodal.max_tilt_rad)
                                   if sampler == "antipodal" else 0.0)  # a tilted approach: its line's front
        assert lower - 1e-9 <= g.position[0] <= upper + 1e-9
    assert all(a.score <= b.score for a, b in zip(grasps, grasps[1:]))


# --------------------------------------------------------------------------------------------
# Planes and the opening (drawer front, door hinge and angle)
# --------------------------------------------------------------------------------------------
def _panel(rng, angle, hinge=np.array([-0.02, 0.4, 0.0]), width=0.5, n=2000):
    """A door's front face (x = -0.04 when closed, hinge on the left = +y) turned by ``angle``."""
    s = rng.uniform(0, width, n)  # distance from the hinge along the door
    z = rng.uniform(0.3, 0.9, n)
    free_dir = np.array([-np.sin(angle), -np.cos(angle), 0.0])  # closed: towards -y
    normal = np.array([-np.cos(angle), np.sin(angle), 0.0])
    pts = hinge + np.outer(s, free_dir) + 0.02 * normal + np.outer(z, [0, 0, 1])
    return pts, normal


def test_fit_plane_with_outliers_and_constraints():
    rng = np.random.default_rng(5)
    plane_pts = np.column_stack([rng.uniform(-1, 1, 500), rng.uniform(-1, 1, 500), np.full(500, 0.3)])
    noise = rng.uniform(-1, 1, (200, 3))
    pl = fit_plane(np.concatenate([plane_pts, noise]), 0.005, 200, 0)
    assert pl.seen and abs(abs(pl.normal[2]) - 1) < 1e-6 and abs(pl.point_m[2] - 0.3) < 1e-3
    assert not fit_plane(plane_pts, 0.005, 200, 0, max_tilt_deg=20, min_inliers=100).seen  # only vertical planes
    assert not fit_plane(np.zeros((2, 3)), 0.005, 10).seen


def test_drawer_opening_on_a_synthetic_front():
    rng = np.random.default_rng(6)
    front = np.column_stack([np.zeros(1500), rng.uniform(-0.3, 0.3, 1500), rng.uniform(0.3, 0.5, 1500)])
    closed_x = O.front_x(front)
    assert closed_x == pytest.approx(0.0)
    for d in (0.0, 0.05, 0.2):
        # an opened drawer also shows its sides, behind its front: they must not move the front
        side = np.column_stack([rng.uniform(-d, 0, 300), np.full(300, 0.3), rng.uniform(0.3, 0.45, 300)])
        now = O.front_x(np.concatenate([front - [d, 0, 0], side]))
        assert abs(closed_x - now - d) < 0.002


def test_door_angle_hinge_side_and_hinge_line():
    rng = np.random.default_rng(7)
    closed, _ = _panel(rng, 0.0)
    handle_centroid = np.array([-0.08, -0.05, 0.6])  # near the free edge (-y)
    hinge = O.estimate_hinge(closed, handle_centroid, -0.04, 0.02)
    assert hinge.open_sign == -1.0  # a left hinge (+y): the door turns about -z
    assert hinge.x_m == pytest.approx(-0.02) and hinge.y_m == pytest.approx(0.4, abs=0.005)
    assert hinge.width_m == pytest.approx(0.5, abs=0.01)
    min_radius = 0.25 * hinge.width_m
    closed_dir = O.panel_direction(closed, hinge, min_radius)
    for angle in (0.0, 0.3, 1.0, 1.8):
        pts, _ = _panel(rng, angle)
        assert O.door_angle(pts, hinge, closed_dir, min_radius) == pytest.approx(angle, abs=np.radians(1))
        turned = O.rotate_about_hinge(closed, hinge, angle)  # the closed panel carried by the door
        assert O.door_angle(turned, hinge, closed_dir, min_radius) == pytest.approx(angle, abs=np.radians(1))


def _flap(rng, angle, bottom: bool, n=2000):
    """A door's front face 0.6 m wide, 0.4 m tall, hinged at its bottom (z = 0.3) or top
    (z = 0.7) edge on the plane x = -0.02, turned out towards -x by ``angle``."""
    s = rng.uniform(0, 0.4, n)  # distance from the hinge along the door
    y = rng.uniform(-0.3, 0.3, n)
    up = 1.0 if bottom else -1.0
    free_dir = np.array([-np.sin(angle), 0.0, up * np.cos(angle)])
    hinge = np.array([-0.02, 0.0, 0.3 if bottom else 0.7])
    return hinge + np.outer(s, free_dir) + np.outer(y, [0, 1, 0])


@pytest.mark.parametrize("bottom", [True, False])
def test_a_handle_mid_width_near_an_edge_means_a_hinge_at_the_opposite_edge(bottom):
    rng = np.random.default_rng(3)
    closed = _flap(rng, 0.0, bottom)
    handle = np.array([-0.06, 0.01, 0.66 if bottom else 0.34])  # near the free edge, mid-width
    rule = O.HingeRule(horizontal=True, centred_max=0.5, edge_min=0.45)
    hinge = O.estimate_hinge(closed, handle, -0.02, 0.0, rule)
    assert hinge.axis == "y" and not hinge.vertical
    assert hinge.open_sign == (-1.0 if bottom else 1.0)  # bottom: about -y, the top comes towards -x
    assert hinge.z_m == pytest.approx(0.3 if bottom else 0.7, abs=0.005) and hinge.width_m == pytest.approx(0.4, abs=0.01)
    closed_dir = O.panel_direction(closed, hinge, 0.1)
    for angle in (0.3, 1.0, 1.5):
        turned = _flap(rng, angle, bottom)
        assert O.door_angle(turned, hinge, closed_dir, 0.1) == pytest.approx(angle, abs=np.radians(1))
        carried = O.rotate_about_hinge(closed, hinge, angle)
        assert O.door_angle(carried, hinge, closed_dir, 0.1) == pytest.approx(angle, abs=np.radians(1))
        # a hand on the handle turns with the door: its approach (+x) tilts like the panel's normal
        R = O.hinge_rotation(hinge, angle)
        normal = R @ np.array([1.0, 0.0, 0.0])
        assert normal[0] == pytest.approx(np.cos(angle)) and normal[2] == pytest.approx((1 if bottom else -1) * np.sin(angle))
        p = O.rotate_about_hinge(handle, hinge, angle)
        assert O.radius_from_hinge(p, hinge) == pytest.approx(O.radius_from_hinge(handle, hinge))
        turn = hinge.open_sign * (O.bearing_about_hinge(p, hinge) - O.bearing_about_hinge(handle, hinge))
        assert turn == pytest.approx(angle)
    # the seed's rule (vertical only) reads the same door as hinged at a side
    assert O.estimate_hinge(closed, handle, -0.02, 0.0).vertical


def test_a_side_door_handle_keeps_a_vertical_hinge_under_the_horizontal_rule():
    rng = np.random.default_rng(7)
    closed, _ = _panel(rng, 0.0)  # 0.5 m wide (y 0.4 .. -0.1), 0.6 m tall (z 0.3 .. 0.9)
    rule = O.HingeRule(horizontal=True, centred_max=0.5, edge_min=0.45)
    for handle in ([-0.08, -0.05, 0.6], [-0.08, -0.05, 0.85], [-0.08, 0.12, 0.72]):  # near the free side,
        hinge = O.estimate_hinge(closed, np.array(handle), -0.04, 0.02, rule)   # or mid-width but mid-height
        assert hinge.vertical and hinge.open_sign == -1.0


def test_opening_with_too_few_points_is_unknown():
    hinge = O.Hinge(0.0, 0.4, -1.0, 0.5)
    assert O.front_x(np.zeros((4, 3))) is None
    assert O.estimate_hinge(np.zeros((9, 3)), np.zeros(3), 0.0, 0.02) is None
    assert O.panel_direction(np.zeros((4, 3)), hinge, 0.1) is None
    assert O.door_angle(np.array([[0.0, 0.4, 0.5]] * 20), hinge, 0.0, 0.1) is None  # all at the hinge


@HYP
@given(st.integers(0, 2 ** 31 - 1), st.integers(0, 300))
def test_opening_on_random_clouds(seed, n):
    rng = np.random.default_rng(seed)
    pts = rng.normal(0, rng.uniform(0.001, 1), (n, 3))
    x = O.front_x(pts)
    assert x is None or np.isfinite(x)
    hinge = O.estimate_hinge(pts, rng.normal(0, 0.1, 3), 0.0, 0.02)
    if hinge is not None:
        assert hinge.open_sign in (-1.0, 1.0) and hinge.width_m >= 0
        closed = O.panel_direction(pts, hinge, 0.25 * hinge.width_m)
        if closed is not None:
            angle = O.door_angle(pts[::-1], hinge, closed, 0.25 * hinge.width_m)
            assert angle is not None and -np.pi <= angle <= np.pi


# --------------------------------------------------------------------------------------------
# Bucket rim and chair centre
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("thickness", [0.012, 0.02, 0.09])
def test_rim_height_and_decision_on_synthetic_bucket(thickness):
    pts = synthetic_bucket(np.random.default_rng(8), thickness)
    assert pts[:, 2].max() > 0.4  # the handle rises well above the rim
    rim = estimate_rim(pts)
    assert rim.seen and abs(rim.height_m - 0.3) < 0.005
    assert abs(rim.thickness_m - thickness) < 0.01
    assert rim.graspable == (thickness <= CFG.rim.thin_rim_max_m)
    assert np.linalg.norm(rim.centre_m[:2]) < 0.01


def test_chair_centre_beats_the_plain_mean():
    rng = np.random.default_rng(9)
    errs, mean_errs = [], []
    for k in range(6):
        yaw = rng.uniform(-np.pi, np.pi)
        c = rng.uniform(-1, 1, 2)
        behind = -np.array([np.cos(yaw), np.sin(yaw)])
        view_dir = behind + rng.uniform(-0.5, 0.5, 2)
        view_xy = c + 1.5 * view_dir / np.linalg.norm(view_dir)
        pts = synthetic_chair(rng, yaw, c, np.array([*view_xy, 2.0]))
        frame = estimate_chair_frame(pts, view_xy)
        assert frame.seen
        errs.append(np.linalg.norm(frame.centre_m[:2] - c))
        mean_errs.append(np.linalg.norm(frame.mean_m[:2] - c))
        assert abs((frame.heading_rad - yaw + np.pi) % (2 * np.pi) - np.pi) < np.radians(10)
    assert np.median(errs) < 0.05 and np.median(errs) * 2 < np.median(mean_errs)


@HYP
@given(st.integers(0, 2 ** 31 - 1), st.integers(0, 400))
def test_rim_and_chair_on_random_clouds(seed, n):
    rng = np.random.default_rng(seed)
    pts = rng.normal([0, 0, 0.5], rng.uniform(0.001, 1), (n, 3))
    rim = estimate_rim(pts)
    if rim.seen:
        assert np.isfinite(rim.height_m) and rim.thickness_m >= 0 and rim.radius_m > 0
    chair = estimate_chair_frame(pts, [1.0, 0.0])
    if chair.seen:
        assert np.all(np.isfinite(chair.centre_m)) and np.isfinite(chair.heading_rad)


def test_rim_and_chair_not_seen_on_empty_input():
    assert not estimate_rim(np.zeros((0, 3))).seen
    assert not estimate_rim(None).seen
    assert not estimate_chair_frame(np.zeros((5, 3))).seen


# --------------------------------------------------------------------------------------------
# Fixture format
# --------------------------------------------------------------------------------------------
def test_fixture_roundtrip(tmp_path):
    rng = np.random.default_rng(10)
    xyz = rng.uniform(-3, 3, (500, 3)).astype(np.float32)
    seg = rng.random((500, 3)) < 0.2
    obs = make_obs("OpenCabinetDrawer", xyz, seg)
    obs["pointcloud"]["rgb"] = rng.random((500, 3)).astype(np.float32)
    path = save_fixture(tmp_path / "x.npz", {"task": "OpenCabinetDrawer", "split": "test"},
                        [Frame("approach", 3, obs, {"handle_centroid": np.array([1.0, 2.0, 3.0])})])
    fx = load_fixture(path)
    fr = fx.frames[0]
    assert fx.task == "OpenCabinetDrawer" and fr.kind == "approach" and fr.step == 3
    assert np.abs(fr.obs["pointcloud"]["xyz"] - xyz).max() <= 0.00013
    assert np.array_equal(fr.obs["pointcloud"]["seg"], seg)
    assert np.abs(fr.obs["pointcloud"]["rgb"] - obs["pointcloud"]["rgb"]).max() <= 0.5 / 255 + 1e-6
    assert fr.truth["handle_centroid"].tolist() == [1.0, 2.0, 3.0]
    assert isinstance(fx.frames[0].obs["pointcloud"]["xyz"], np.ndarray)
    assert Plane(False).seen is False
