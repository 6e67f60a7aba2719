"""Perception unit tests: synthetic geometry, bad input (hypothesis), the sim-free boundary.

No simulator here; the accuracy tests on recorded fixtures are in test_perception_fixtures.py.
"""
import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from az_manipulator.obs_format import ObservationError, agent_layout
from az_manipulator.perception import (HandleAccumulator, OpeningTracker, PerceptionConfig, capture_front,
                                       default_config, door_opening, drawer_opening, estimate_handle, fit_plane,
                                       sample_antipodal_grasps, split_observation, voxel_downsample)
from az_manipulator.perception.cloud import largest_cluster, valid_points
from az_manipulator.perception.fixtures import Frame, load_fixture, save_fixture
from az_manipulator.perception.grasps import estimate_normals, estimate_normals_numpy
from az_manipulator.perception.planes import Plane
from az_manipulator.policies.bucket.perception import estimate_rim
from az_manipulator.policies.chair.perception import estimate_chair_frame

PERCEPTION_DIR = Path(__file__).resolve().parents[1] / "az_manipulator" / "perception"
CFG = default_config()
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
            "acc = P.HandleAccumulator(); acc.add(np.random.rand(60, 3) * 0.05 + [0, 0, 0.5])\n"
            "P.sample_antipodal_grasps(acc.points, acc.estimate)\n"
            "bad = [m for m in sys.modules if m.split('.')[0] in ('mani_skill', 'sapien')]\n"
            "assert not bad, bad\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr


def test_perception_sources_name_no_simulator_module():
    for path in PERCEPTION_DIR.glob("*.py"):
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
    assert cfg.handle.ready_min_points == 50 and cfg.handle.ready_min_steps == 10
    assert cfg.grasp.max_width_m < cfg.grasp.gripper_max_opening_m == 0.08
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
# Handles and grasps
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("vertical", [False, True])
def test_bar_handle_centroid_orientation_and_grasps(vertical):
    rng = np.random.default_rng(1)
    handle, front, centre = bar_handle_scene(rng, vertical)
    acc = HandleAccumulator()
    est = acc.add(handle, front)
    assert est.seen and est.ready
    assert est.orientation == ("vertical" if vertical else "horizontal")
    assert np.linalg.norm(est.centroid_m - centre) < 0.01
    assert abs(est.front_normal @ [-1, 0, 0]) > 0.99 and est.front_normal[0] < 0
    grasps = sample_antipodal_grasps(acc.points, est, acc.surface_points)
    assert grasps
    best = grasps[0]
    assert np.linalg.norm(best.position_m - centre) < 0.02
    assert np.allclose(best.approach, [1, 0, 0], atol=1e-6)  # into the front
    expected_closing = [0, 0, 1] if not vertical else [0, 1, 0]
    assert abs(best.closing @ expected_closing) > 0.999
    assert best.kind == ("vertical" if not vertical else "horizontal")
    assert 0.01 < best.width_m <= CFG.grasp.max_width_m
    r = best.rotation
    assert np.allclose(r.T @ r, np.eye(3), atol=1e-9) and np.linalg.det(r) > 0
    assert best.clearance_m >= CFG.grasp.min_clearance_m
    assert all(a.score >= b.score for a, b in zip(grasps, grasps[1:]))


def test_knob_is_classified_as_knob():
    rng = np.random.default_rng(2)
    d = rng.normal(size=(3000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    centre = np.array([-0.05, 0.0, 0.7])
    knob = _visible(centre + 0.015 * d, d, np.array([-1.0, 0.0, 1.4]))
    front = np.column_stack([np.zeros(2000), rng.uniform(-0.3, 0.3, 2000), rng.uniform(0.5, 0.9, 2000)])
    acc = HandleAccumulator()
    est = acc.add(knob, front)
    assert est.orientation == "knob"
    assert np.linalg.norm(est.centroid_m - centre) < 0.01
    assert sample_antipodal_grasps(acc.points, est, acc.surface_points)


def test_accumulator_ready_after_50_points_or_10_steps():
    acc = HandleAccumulator()
    few = np.array([[0.0, 0.0, 0.5], [0.0, 0.01, 0.5], [0.0, 0.02, 0.5], [0.0, 0.03, 0.5], [0.0, 0.04, 0.5],
                    [0.0, 0.05, 0.5]])
    for step in range(1, 10):
        est = acc.add(few)
        assert est.seen and not est.ready, step  # 6 distinct points, fewer than 10 steps
    assert acc.add(few).ready  # the 10th step
    acc.reset()
    assert not acc.estimate.seen and acc.n_steps == 0
    grid = np.stack(np.meshgrid(np.arange(10) * 0.01, np.arange(6) * 0.01, [0.5]), -1).reshape(-1, 3)
    assert acc.add(grid).ready  # 60 points at once


def test_accumulator_merges_and_voxelises_repeated_views():
    acc = HandleAccumulator()
    p = np.random.default_rng(3).uniform(0, 0.1, (200, 3))
    acc.add(p)
    n1 = len(acc.points)
    acc.add(p)
    assert len(acc.points) == n1 and acc.n_steps == 2


def test_empty_and_bad_handle_input_is_not_seen():
    acc = HandleAccumulator()
    assert not acc.add(np.zeros((0, 3))).seen
    assert not acc.add(np.full((10, 3), np.nan)).seen
    assert not acc.add(None).seen
    assert not estimate_handle(np.zeros((2, 3))).seen
    assert sample_antipodal_grasps(np.zeros((0, 3)), acc.estimate) == []
    with pytest.raises(ObservationError):
        acc.add(np.zeros((4, 2)))


@HYP
@given(st.integers(0, 2 ** 31 - 1), st.integers(0, 120), st.floats(0.001, 0.3))
def test_handle_and_grasps_on_random_clouds(seed, n, spread):
    rng = np.random.default_rng(seed)
    pts = rng.normal([0, 0, 0.5], spread, (n, 3))
    if n and rng.random() < 0.3:
        pts[rng.integers(n)] = np.nan
    surf = rng.normal([0.05, 0, 0.5], spread, (rng.integers(0, 100), 3))
    acc = HandleAccumulator()
    est = acc.add(pts, surf)
    if est.seen:
        assert np.all(np.isfinite(est.centroid_m)) and est.orientation in ("horizontal", "vertical", "knob")
        assert abs(np.linalg.norm(est.axis) - 1) < 1e-9
    for g in sample_antipodal_grasps(acc.points, est, acc.surface_points):
        assert CFG.grasp.min_width_m <= g.width_m <= CFG.grasp.max_width_m + 1e-9
        assert np.allclose(g.rotation.T @ g.rotation, np.eye(3), atol=1e-6)
        assert 0 <= g.score <= 1 and g.kind in ("vertical", "horizontal")


def test_numpy_normals_match_open3d():
    rng = np.random.default_rng(4)
    p, n_true = _cylinder(rng, [0, 0, 0], [0, 1, 0], 0.01, 0.2, 2000)
    a = estimate_normals(p, 0.012, 16)
    b = estimate_normals_numpy(p, 0.012, 16)
    assert np.median(np.abs(np.sum(a * b, axis=1))) > 0.99
    assert np.median(np.abs(np.sum(a * n_true, axis=1))) > 0.95


# --------------------------------------------------------------------------------------------
# Planes and open detection
# --------------------------------------------------------------------------------------------
def _panel(rng, angle, hinge=np.array([-0.02, 0.4, 0.0]), width=0.5, n=2000):
    """A door's front face (x = 0 when closed, hinge on the left = +y) turned by ``angle``."""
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


def test_drawer_displacement_on_synthetic_front():
    rng = np.random.default_rng(6)
    front = np.column_stack([np.zeros(1500), rng.uniform(-0.3, 0.3, 1500), rng.uniform(0.3, 0.5, 1500)])
    handle = np.array([[-0.05, 0, 0.4], [-0.05, 0.01, 0.4], [-0.05, 0.02, 0.4]])
    ref = capture_front(front, handle)
    assert ref.seen and np.allclose(ref.plane.normal, [-1, 0, 0], atol=1e-6)
    for d in (0.0, 0.05, 0.2):
        moved = front - [d, 0, 0]
        side = np.column_stack([rng.uniform(-d, 0, 300) + 0.0, np.full(300, 0.3), rng.uniform(0.3, 0.45, 300)])
        out = drawer_opening(ref, np.concatenate([moved, side + [-0.0, 0, 0]]))
        assert out.seen and abs(out.displacement_m - d) < 0.002


def test_door_angle_hinge_side_and_hinge_line():
    rng = np.random.default_rng(7)
    closed, n0 = _panel(rng, 0.0)
    handle = closed[np.argsort(closed[:, 1])[:5]] + [-0.04, 0, 0]  # near the free edge (-y)
    tracker = OpeningTracker("door")
    assert tracker.start(closed, handle)
    assert tracker.reference.hinge_direction @ [0, 1, 0] > 0.99
    for angle in (0.0, 0.3, 1.0, 1.8):
        pts, _ = _panel(rng, angle)
        out = tracker.update(pts)  # no handle points: the tracker's history orients the plane
        assert out.seen and abs(out.angle_rad - angle) < np.radians(1), (angle, out.angle_rad)
        assert out.hinge_side == "left"
        if angle > 0.1:
            assert np.linalg.norm(out.hinge_point_m[:2] - [-0.02, 0.4]) < 0.01


def test_opening_with_too_few_points_is_not_seen():
    assert not capture_front(np.zeros((3, 3))).seen
    assert not capture_front(np.random.rand(100, 3) * [0, 1, 1]).seen  # no handle, no viewpoint
    ref = capture_front(np.random.rand(100, 3) * [0, 1, 1], viewpoint_m=[-1, 0.5, 1])
    assert ref.seen
    assert not drawer_opening(ref, np.zeros((0, 3))).seen
    assert not door_opening(ref, [[np.nan, 0, 0]] * 50).seen
    with pytest.raises(ValueError):
        OpeningTracker("window")


@HYP
@given(st.integers(0, 2 ** 31 - 1), st.integers(0, 300))
def test_opening_on_random_clouds(seed, n):
    rng = np.random.default_rng(seed)
    pts = rng.normal(0, rng.uniform(0.001, 1), (n, 3))
    handle = rng.normal(0, 0.1, (rng.integers(0, 10), 3))
    for kind in ("drawer", "door"):
        tr = OpeningTracker(kind)
        tr.start(pts, handle)
        out = tr.update(pts[::-1], handle)
        if out.seen:
            value = out.displacement_m if kind == "drawer" else out.angle_rad
            assert np.isfinite(value)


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
