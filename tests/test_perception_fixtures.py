"""Perception accuracy on recorded TEST-split observations against the simulator's ground truth.

The cabinet handle, grasps and opening are measured on the cabinet policies' own perception
(:mod:`az_manipulator.policies.cabinet.perception`, ``.opening``, merged by ``CabinetEpisode``
as at run time). No simulator: the fixtures in tests/data were recorded with
``az-manipulator record`` (az_manipulator/sim/recording.py). Each test prints what it measured
(``pytest -s``)."""
from functools import lru_cache

import numpy as np
import pytest
from scipy.spatial import cKDTree

from az_manipulator.obs_format import agent_layout
from az_manipulator.perception import split_observation
from az_manipulator.perception.fixtures import DATA_DIR, fixture_paths, load_fixture
from az_manipulator.policies.bucket.perception import bucket_points, estimate_rim
from az_manipulator.policies.cabinet import opening as O
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.episode import CabinetEpisode
from az_manipulator.policies.cabinet.perception import estimate_handle, target_points
from az_manipulator.policies.cabinet.policy import HANDLE, LINK
from az_manipulator.policies.chair.perception import chair_points, estimate_chair_frame

CABINET_TASKS = ("OpenCabinetDrawer", "OpenCabinetDoor")
MAX_FIXTURE_MB = 30.0


@lru_cache(maxsize=None)
def fixtures(task: str, split: str = "test"):
    paths = fixture_paths(task, split)
    if not paths:
        pytest.fail(f"no {split} fixtures for {task} in {DATA_DIR}; record them with `az-manipulator record`")
    return tuple(load_fixture(p) for p in paths)


def _handle_and_link(frame):
    return target_points(frame.obs["pointcloud"], HANDLE, LINK)


@lru_cache(maxsize=None)
def cabinet_config(task: str) -> CabinetPolicyConfig:
    return CabinetPolicyConfig.load(task, "default")


def merged_episode(fx) -> CabinetEpisode:
    """The policy's episode state after the fixture's approach frames."""
    episode = CabinetEpisode(cabinet_config(fx.task), "drawer" if fx.task == "OpenCabinetDrawer" else "door")
    for fr in fx.frames_of("approach"):
        episode.update(*_handle_and_link(fr))
    return episode


@lru_cache(maxsize=None)
def handle_results(task: str):
    """Per fixture: (fixture, the policy's episode state after all approach frames)."""
    return tuple((fx, merged_episode(fx)) for fx in fixtures(task))


def test_fixtures_are_small_and_complete():
    files = sorted(DATA_DIR.glob("*.npz"))
    total_mb = sum(f.stat().st_size for f in files) / 1e6
    print(f"\n{len(files)} fixture files, {total_mb:.1f} MB")
    assert total_mb < MAX_FIXTURE_MB
    for task in CABINET_TASKS + ("PushChair", "MoveBucket"):
        for split in ("train", "test"):
            assert fixture_paths(task, split), (task, split)
    for fx in fixtures("OpenCabinetDrawer") + fixtures("PushChair"):
        for fr in fx.frames:
            pc = fr.obs["pointcloud"]
            arms = "single" if "Cabinet" in fx.task else "dual"
            assert fr.obs["agent"].shape == (agent_layout(arms)["_size"].stop,)
            assert pc["xyz"].dtype == np.float32 and pc["seg"].dtype == bool
            assert pc["seg"].any(axis=0).all()  # every mask has points


@pytest.mark.parametrize("task", CABINET_TASKS)
def test_handle_centroid_in_the_front_plane_within_5mm(task):
    """The estimate is the middle of the seen part in the front plane (y, z) and its seen front in
    depth: the camera sees a bar's front half, so the true middle lies up to a radius deeper (the
    grasp's depth comes from the seen front and width instead)."""
    in_plane, full = [], []
    for fx, episode in handle_results(task):
        est = episode.handle
        assert est is not None and est.ready, fx.path.name
        d = est.centroid - fx.frames[0].truth["handle_centroid"]
        in_plane.append(np.linalg.norm(d[1:]))
        full.append(np.linalg.norm(d))
    in_plane, full = np.array(in_plane), np.array(full)
    print(f"\n{task}: handle centroid error in the front plane median {np.median(in_plane) * 1000:.1f} mm, "
          f"max {in_plane.max() * 1000:.1f} mm; 3-D median {np.median(full) * 100:.2f} cm, max "
          f"{full.max() * 100:.2f} cm over {len(full)} fixtures")
    assert np.median(in_plane) <= 0.005 and in_plane.max() <= 0.01
    assert np.median(full) <= 0.015 and full.max() <= 0.02


def test_handle_shape_matches_the_handle_style():
    expected = {("OpenCabinetDrawer", "horizontal_bar"): "horizontal", ("OpenCabinetDrawer", "edge_pull"): "horizontal",
                ("OpenCabinetDoor", "vertical_bar"): "vertical", ("OpenCabinetDoor", "edge_pull"): "vertical",
                ("OpenCabinetDrawer", "vertical_bar"): "vertical", ("OpenCabinetDoor", "horizontal_bar"): "horizontal"}
    right, total = 0, 0
    for task in CABINET_TASKS:
        for fx, episode in handle_results(task):
            style = fx.meta["handle_style"]
            want = "knob" if style == "knob" else expected[(task, style)]
            right += episode.handle.shape(cabinet_config(task).handle.round_ratio) == want
            total += 1
    print(f"\nhandle shape right for {right}/{total}")
    assert right >= 0.9 * total


def test_top3_grasp_within_2cm_of_the_handle_for_95_percent():
    good, total, best_d = 0, 0, []
    for task in CABINET_TASKS:
        for fx, episode in handle_results(task):
            truth = fx.frames_of("approach")[-1].truth
            surface = cKDTree(truth["handle_surface"])
            top = episode.grasps[:3]
            d = [surface.query(g.position)[0] for g in top]
            into_front = [float(g.approach_axis @ -truth["front_normal"]) > np.cos(np.radians(10)) for g in top]
            ok = any(di <= 0.02 and f for di, f in zip(d, into_front))
            good += ok
            total += 1
            best_d.append(min(d) if d else np.inf)
    print(f"\ntop-3 grasp (TCP) within 2 cm of the handle: {good}/{total}; median best distance "
          f"{np.median(best_d) * 100:.2f} cm")
    assert good >= 0.95 * total


def test_drawer_opening_within_1cm():
    errors = []
    for fx in fixtures("OpenCabinetDrawer"):
        closed_x = O.front_x(_handle_and_link(fx.frames[0])[1])
        assert closed_x is not None, fx.path.name
        for fr in fx.frames_of("open"):
            now = O.front_x(_handle_and_link(fr)[1])
            assert now is not None, (fx.path.name, fr.step)
            errors.append(abs(closed_x - now - float(fr.truth["joint_offset"])))
    errors = np.array(errors)
    print(f"\ndrawer opening error median {np.median(errors) * 1000:.1f} mm, max {errors.max() * 1000:.1f} mm "
          f"over {len(errors)} frames")
    assert errors.max() <= 0.01


def test_door_angle_within_5_degrees_and_hinge_found():
    angle_err, hinge_err, sides = [], [], []
    thickness = cabinet_config("OpenCabinetDoor").door.panel_thickness_m
    for fx in fixtures("OpenCabinetDoor"):
        handle, link = _handle_and_link(fx.frames[0])
        est = estimate_handle(handle, link, 1, cabinet_config("OpenCabinetDoor").handle)
        assert est is not None, fx.path.name
        hinge = O.estimate_hinge(link, est.centroid, est.face_x_m, thickness)
        assert hinge is not None, fx.path.name
        min_radius = 0.25 * hinge.width_m  # as CabinetEpisode measures it
        closed = O.panel_direction(link, hinge, min_radius)
        sides.append((hinge.open_sign < 0) == (fx.meta["hinge_side"] == "left"))  # a left (+y) hinge turns about -z
        for fr in fx.frames_of("open"):
            angle = O.door_angle(_handle_and_link(fr)[1], hinge, closed, min_radius)
            assert angle is not None, (fx.path.name, fr.step)
            angle_err.append(abs(angle - float(fr.truth["joint_offset"])))
            # distance of the estimated hinge line from the true one, horizontally
            axis, point = fr.truth["hinge_axis"], fr.truth["hinge_point"]
            rel = np.array([hinge.x_m, hinge.y_m, point[2]]) - point
            hinge_err.append(np.linalg.norm(rel - (rel @ axis) * axis))
    angle_err = np.degrees(angle_err)
    print(f"\ndoor angle error median {np.median(angle_err):.2f} deg, max {angle_err.max():.2f} deg; hinge side "
          f"right {sum(sides)}/{len(sides)}; hinge line error median {np.median(hinge_err) * 100:.2f} cm, "
          f"max {np.max(hinge_err) * 100:.2f} cm")
    assert angle_err.max() <= 5.0
    assert all(sides)
    assert np.median(hinge_err) <= 0.03


def test_rim_height_within_1cm_and_grasp_or_hug_right_for_95_percent():
    good, total, height_err, decisions = 0, 0, [], []
    for fx in fixtures("MoveBucket"):
        for fr in fx.frames:
            rim = estimate_rim(bucket_points(fr.obs))
            t = fr.truth
            h_ok = rim.seen and abs(rim.height_m - float(t["rim_height"])) <= 0.01
            d_ok = rim.seen and rim.graspable == bool(t["graspable"])
            good += h_ok and d_ok
            total += 1
            height_err.append(abs(rim.height_m - float(t["rim_height"])) if rim.seen else np.inf)
            decisions.append(d_ok)
    print(f"\nrim height error median {np.median(height_err) * 1000:.1f} mm, max {np.max(height_err) * 1000:.1f} mm; "
          f"decision right {sum(decisions)}/{total}; both right {good}/{total} frames")
    assert good >= 0.95 * total


def test_chair_centre_error_at_least_twice_smaller_than_the_plain_mean():
    errors, mean_errors, heading_err = [], [], []
    base_xy = agent_layout("dual")["base_xy"]
    for fx in fixtures("PushChair"):
        for fr in fx.frames:
            pts = chair_points(fr.obs)
            frame = estimate_chair_frame(pts, fr.obs["agent"][base_xy])
            assert frame.seen, (fx.path.name, fr.step)
            centre = fr.truth["chair_centre"][:2]
            errors.append(np.linalg.norm(frame.centre_m[:2] - centre))
            mean_errors.append(np.linalg.norm(frame.mean_m[:2] - centre))
            heading_err.append(abs((frame.heading_rad - float(fr.truth["chair_heading"]) + np.pi) % (2 * np.pi) - np.pi))
    med, med_mean = np.median(errors), np.median(mean_errors)
    print(f"\nchair centre error median {med * 100:.1f} cm (max {np.max(errors) * 100:.1f}) vs plain mean "
          f"{med_mean * 100:.1f} cm over {len(errors)} frames; heading error median "
          f"{np.degrees(np.median(heading_err)):.1f} deg")
    assert 2 * med <= med_mean
    assert np.degrees(np.median(heading_err)) < 10


@pytest.mark.parametrize("task", CABINET_TASKS)
def test_train_split_fixtures_give_handle_estimates(task):
    for fx in fixtures(task, "train"):
        episode = merged_episode(fx)
        assert episode.handle is not None and episode.handle.ready and episode.grasps
        assert np.linalg.norm(episode.handle.centroid - fx.frames[0].truth["handle_centroid"]) < 0.02


def test_recorded_truth_lines_up_with_the_rendered_handle():
    """The recorder's ground truth and the rendered handle mask agree (frames, poses, units)."""
    for task in CABINET_TASKS:
        for fx in fixtures(task):
            for fr in fx.frames:
                handle = split_observation(fr.obs, task).points("handle")
                if len(handle) < 5:
                    continue
                d, _ = cKDTree(fr.truth["handle_surface"]).query(handle)
                assert np.median(d) < 0.01, (fx.path.name, fr.kind, fr.step, np.median(d))


def test_record_command_parses_without_the_simulator():
    import subprocess
    import sys

    code = ("import sys\nfrom az_manipulator.sim import recording\n"
            "a = recording.build_parser().parse_args(['--tasks', 'OpenCabinetDoor', '--splits', 'test'])\n"
            "assert a.tasks == ['OpenCabinetDoor'] and a.splits == ['test']\n"
            "assert not [m for m in sys.modules if m.split('.')[0] in ('mani_skill', 'sapien')]\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
