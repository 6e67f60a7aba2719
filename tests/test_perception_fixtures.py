"""Perception accuracy on recorded TEST-split observations against the simulator's ground truth.

No simulator: the fixtures in tests/data were recorded with ``az-manipulator record``
(az_manipulator/recording.py). Each test prints what it measured (``pytest -s``)."""
from functools import lru_cache

import numpy as np
import pytest
from scipy.spatial import cKDTree

from az_manipulator.obs_format import agent_layout
from az_manipulator.perception import HandleAccumulator, OpeningTracker, sample_antipodal_grasps, split_observation
from az_manipulator.perception.fixtures import DATA_DIR, fixture_paths, load_fixture
from az_manipulator.policies.bucket.perception import bucket_points, estimate_rim
from az_manipulator.policies.chair.perception import chair_points, estimate_chair_frame

CABINET_TASKS = ("OpenCabinetDrawer", "OpenCabinetDoor")
MAX_FIXTURE_MB = 30.0


@lru_cache(maxsize=None)
def fixtures(task: str, split: str = "test"):
    paths = fixture_paths(task, split)
    if not paths:
        pytest.fail(f"no {split} fixtures for {task} in {DATA_DIR}; record them with `az-manipulator record`")
    return tuple(load_fixture(p) for p in paths)


def _link_and_handle(cloud):
    h = cloud.mask("handle")
    return cloud.xyz[cloud.mask("target_link") & ~h], cloud.xyz[h]


@lru_cache(maxsize=None)
def handle_results(task: str):
    """Per fixture: (fixture, accumulator after all approach frames, grasps)."""
    out = []
    for fx in fixtures(task):
        acc = HandleAccumulator()
        for fr in fx.frames_of("approach"):
            acc.add_observation(split_observation(fr.obs, task))
        grasps = sample_antipodal_grasps(acc.points, acc.estimate, acc.surface_points)
        out.append((fx, acc, grasps))
    return tuple(out)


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
def test_handle_centroid_median_error_within_1cm(task):
    errors = []
    for fx, acc, _ in handle_results(task):
        est = acc.estimate
        assert est.seen, fx.path.name
        errors.append(np.linalg.norm(est.centroid_m - fx.frames[0].truth["handle_centroid"]))
    errors = np.array(errors)
    print(f"\n{task}: handle centroid error median {np.median(errors) * 100:.2f} cm, "
          f"max {errors.max() * 100:.2f} cm over {len(errors)} fixtures")
    assert np.median(errors) <= 0.01


def test_handle_orientation_class_matches_the_handle_style():
    expected = {("OpenCabinetDrawer", "horizontal_bar"): "horizontal", ("OpenCabinetDrawer", "edge_pull"): "horizontal",
                ("OpenCabinetDoor", "vertical_bar"): "vertical", ("OpenCabinetDoor", "edge_pull"): "vertical",
                ("OpenCabinetDrawer", "vertical_bar"): "vertical", ("OpenCabinetDoor", "horizontal_bar"): "horizontal"}
    right, total = 0, 0
    for task in CABINET_TASKS:
        for fx, acc, _ in handle_results(task):
            style = fx.meta["handle_style"]
            want = "knob" if style == "knob" else expected[(task, style)]
            right += acc.estimate.orientation == want
            total += 1
    print(f"\norientation class right for {right}/{total}")
    assert right >= 0.9 * total


def test_top3_grasp_within_2cm_of_the_handle_for_95_percent():
    good, total, best_d = 0, 0, []
    for task in CABINET_TASKS:
        for fx, acc, grasps in handle_results(task):
            truth = fx.frames_of("approach")[-1].truth
            surface = cKDTree(truth["handle_surface"])
            d = [surface.query(g.position_m)[0] for g in grasps[:3]]
            into_front = [float(g.approach @ -truth["front_normal"]) > np.cos(np.radians(10)) for g in grasps[:3]]
            ok = any(di <= 0.02 and f for di, f in zip(d, into_front))
            good += ok
            total += 1
            best_d.append(min(d) if d else np.inf)
    print(f"\ntop-3 grasp within 2 cm of the handle: {good}/{total}; median best distance "
          f"{np.median(best_d) * 100:.2f} cm")
    assert good >= 0.95 * total


def test_drawer_displacement_within_1cm():
    errors = []
    for fx in fixtures("OpenCabinetDrawer"):
        tracker = OpeningTracker("drawer")
        assert tracker.start(*_link_and_handle(split_observation(fx.frames[0].obs, fx.task))), fx.path.name
        for fr in fx.frames_of("open"):
            link, _ = _link_and_handle(split_observation(fr.obs, fx.task))
            out = tracker.update(link)
            assert out.seen, (fx.path.name, fr.step)
            errors.append(abs(out.displacement_m - float(fr.truth["joint_offset"])))
    errors = np.array(errors)
    print(f"\ndrawer displacement error median {np.median(errors) * 1000:.1f} mm, max {errors.max() * 1000:.1f} mm "
          f"over {len(errors)} frames")
    assert errors.max() <= 0.01


def test_door_angle_within_5_degrees_and_hinge_found():
    angle_err, hinge_err, sides = [], [], []
    for fx in fixtures("OpenCabinetDoor"):
        tracker = OpeningTracker("door")
        assert tracker.start(*_link_and_handle(split_observation(fx.frames[0].obs, fx.task))), fx.path.name
        for fr in fx.frames_of("open"):
            link, handle = _link_and_handle(split_observation(fr.obs, fx.task))
            out = tracker.update(link, handle)
            assert out.seen, (fx.path.name, fr.step)
            angle_err.append(abs(out.angle_rad - float(fr.truth["joint_offset"])))
            sides.append(out.hinge_side == fx.meta["hinge_side"])
            # distance of the estimated hinge point from the true hinge line, horizontally
            axis, point = fr.truth["hinge_axis"], fr.truth["hinge_point"]
            rel = out.hinge_point_m - point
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
            rim = estimate_rim(bucket_points(split_observation(fr.obs, fx.task)))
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
            pts = chair_points(split_observation(fr.obs, fx.task))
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
        acc = HandleAccumulator()
        for fr in fx.frames_of("approach"):
            acc.add_observation(split_observation(fr.obs, task))
        assert acc.estimate.seen
        assert np.linalg.norm(acc.estimate.centroid_m - fx.frames[0].truth["handle_centroid"]) < 0.02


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

    code = ("import sys\nfrom az_manipulator import recording\n"
            "a = recording.build_parser().parse_args(['--tasks', 'OpenCabinetDoor', '--splits', 'test'])\n"
            "assert a.tasks == ['OpenCabinetDoor'] and a.splits == ['test']\n"
            "assert not [m for m in sys.modules if m.split('.')[0] in ('mani_skill', 'sapien')]\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
