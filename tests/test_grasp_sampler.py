"""The antipodal grasp sampler (az_manipulator/policies/cabinet/grasp_sampler.py) on synthetic
handle clouds seen from the front and above, as the robot's cameras see them: bars, a tilted bar,
a knob, a thin flush pull, a handful of points and a cloud with strays."""
import dataclasses

import numpy as np
import pytest

from az_manipulator.policies.cabinet import grasp_sampler as G
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.perception import estimate_handle, grasp_candidates

CAB = CabinetPolicyConfig.load("OpenCabinetDrawer", "default")
GRASP = dataclasses.replace(CAB.grasp, sampler="antipodal")
VIEW = np.array([-1.0, 0.2, 1.5])  # the cameras: in front of the cabinet and above its handles


def _visible(points, normals, viewpoint=VIEW):
    return points[np.sum(normals * (viewpoint - points), axis=1) > 0]


def _front(rng, n=2000):
    """The drawer's front face: x = 0, facing -x."""
    return np.column_stack([np.zeros(n), rng.uniform(-0.3, 0.3, n), rng.uniform(0.3, 0.9, n)])


def _bar(rng, axis, radius=0.008, length=0.15, standoff=0.04, n=6000):
    """A round bar ``standoff`` in front of the face (its rear), centre at z = 0.6."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    centre = np.array([-standoff - radius, 0.0, 0.6])
    a = np.cross(axis, [0.3, 0.5, 0.7])
    a /= np.linalg.norm(a)
    b = np.cross(axis, a)
    t, phi = rng.uniform(-length / 2, length / 2, n), rng.uniform(0, 2 * np.pi, n)
    normals = np.outer(np.cos(phi), a) + np.outer(np.sin(phi), b)
    return _visible(centre + np.outer(t, axis) + radius * normals, normals), centre


def _grasps(handle, rng, grasp=GRASP):
    est = estimate_handle(handle, _front(rng), 20, CAB.handle)
    return est, grasp_candidates(est, handle, grasp, CAB.handle.round_ratio)


def _check_depth(est, g):
    """Behind the part's seen front, the fingertips kept off the face."""
    assert est.front_x_m - 1e-9 <= g.position[0] <= est.face_x_m - CAB.grasp.face_clearance_m + 1e-9


@pytest.mark.parametrize("axis, across", [([0, 1, 0], [0, 0, 1]), ([0, 0, 1], [0, 1, 0]),
                                          ([0, 1, 1], [0, 1, -1])])
def test_bar_grasp_closes_across_the_bar_at_its_middle(axis, across):
    rng = np.random.default_rng(11)
    handle, centre = _bar(rng, axis)
    est, grasps = _grasps(handle, rng)
    assert 0 < len(grasps) <= GRASP.max_candidates
    assert all(g.label.startswith("antipodal") for g in grasps)
    best = grasps[0]
    across = np.asarray(across, float) / np.linalg.norm(across)
    # across the bar, also a tilted one (the axis-aligned candidates cannot close at 45 deg)
    assert abs(best.closing_axis @ across) > np.cos(np.radians(12)), best.label
    assert np.linalg.norm(best.position[1:] - centre[1:]) < 0.01
    assert abs(best.closing_axis @ best.approach_axis) < 1e-9
    assert best.approach_axis[0] >= np.cos(GRASP.antipodal.max_tilt_rad) - 1e-9
    _check_depth(est, best)
    assert best.room_to_hook  # 4 cm off the face: the pads fit behind it
    assert all(a.score <= b.score for a, b in zip(grasps, grasps[1:]))


def test_knob_grasp_prefers_the_configured_closing_and_offers_others():
    rng = np.random.default_rng(12)
    d = rng.normal(size=(4000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    centre = np.array([-0.035, 0.0, 0.7])
    knob = _visible(centre + 0.015 * d, d)
    est, grasps = _grasps(knob, rng)
    assert est.is_round(CAB.handle.round_ratio)
    preferred = np.array([0, 0, 1.0]) if GRASP.knob_closing == "vertical" else np.array([0, 1.0, 0])
    assert abs(grasps[0].closing_axis @ preferred) > np.cos(np.radians(15)), grasps[0].label
    assert np.linalg.norm(grasps[0].position[1:] - centre[1:]) < 0.006
    assert len(grasps) >= 3  # a retry gets a different closing direction
    assert min(abs(g.closing_axis @ preferred) for g in grasps) < np.cos(np.radians(30))
    for g in grasps:
        _check_depth(est, g)


def test_full_view_gives_seen_antipodal_pairs_on_a_bar():
    """Seen from all round (merged from several viewpoints), both contacts of a pair are seen."""
    rng = np.random.default_rng(13)
    handle, centre = _bar(rng, [0, 1, 0])
    full, _ = _bar(np.random.default_rng(13), [0, 1, 0])  # the same bar ...
    everywhere = np.concatenate([full, handle * [1, 1, -1] + [0, 0, 1.2]])  # ... and its mirror image in z
    only_seen = dataclasses.replace(GRASP, antipodal=dataclasses.replace(GRASP.antipodal, hidden_contact_m=1.0))
    _, grasps = _grasps(everywhere, rng, only_seen)
    assert grasps[0].label.startswith("antipodal w"), [g.label for g in grasps]  # not "-inferred"
    assert abs(grasps[0].closing_axis[2]) > np.cos(GRASP.antipodal.friction_cone_rad + GRASP.antipodal.max_tilt_rad)
    assert abs(grasps[0].position[2] - centre[2]) < 0.004


def test_thin_flush_pull_is_pinched_or_says_it_fell_back():
    """A 3 mm plate, 15 mm tall, 1 cm off the face: no room to hook behind it."""
    rng = np.random.default_rng(14)
    n = 3000
    plate = np.column_stack([rng.uniform(-0.013, -0.010, n), rng.uniform(-0.05, 0.05, n), rng.uniform(0.6, 0.615, n)])
    face = [(plate[:, 0] < -0.0125), (plate[:, 2] > 0.6135)]  # the faces the cameras see: front and top
    pull = plate[face[0] | face[1]]
    est, grasps = _grasps(pull, rng)
    assert grasps
    best = grasps[0]
    assert best.label.startswith(("antipodal", "fallback("))
    assert abs(best.closing_axis[2]) > np.cos(np.radians(12))  # across the pull's 15 mm
    assert not best.room_to_hook
    _check_depth(est, best)
    assert abs(best.position[2] - 0.6075) < 0.006


def test_few_points_fall_back_to_axis_aligned_and_say_so():
    rng = np.random.default_rng(15)
    handle, _ = _bar(rng, [0, 1, 0], n=6000)
    few = handle[:: len(handle) // (GRASP.antipodal.min_points - 2)][: GRASP.antipodal.min_points - 1]
    est, grasps = _grasps(few, rng)
    assert grasps and all(g.label.startswith(f"fallback({len(few)} points") for g in grasps)
    axis = grasp_candidates(est, few, dataclasses.replace(GRASP, sampler="axis_aligned"), CAB.handle.round_ratio)
    assert [g.label.split(") ", 1)[1] for g in grasps] == [g.label for g in axis]
    assert all(np.allclose(a.position, b.position) for a, b in zip(grasps, axis))


def test_sparse_striped_view_falls_back_and_says_so():
    """A far view: the bar as three scan lines 8 mm apart; no point has a surface around it."""
    rng = np.random.default_rng(20)
    y = np.tile(np.linspace(-0.07, 0.07, 30), 3)
    z = np.repeat([0.592, 0.6, 0.608], 30)
    stripes = np.column_stack([np.full(90, -0.05), y, z]) + rng.normal(0, 2e-4, (90, 3))
    _, grasps = _grasps(stripes, rng)
    assert grasps and all(g.label.startswith("fallback(") and "with a normal" in g.label for g in grasps)


def test_strays_do_not_move_the_grasp():
    rng = np.random.default_rng(16)
    handle, centre = _bar(rng, [0, 1, 0])
    strays = centre + rng.uniform(-0.05, 0.05, (40, 3))  # merged from other viewpoints, off the part
    _, clean = _grasps(handle, np.random.default_rng(1))
    _, noisy = _grasps(np.concatenate([handle, strays]), np.random.default_rng(1))
    assert noisy[0].label.startswith("antipodal")
    assert abs(noisy[0].closing_axis[2]) > np.cos(np.radians(12))
    assert np.linalg.norm(noisy[0].position - clean[0].position) < 0.01


def test_sampling_is_deterministic_and_bounded():
    rng = np.random.default_rng(17)
    handle, _ = _bar(rng, [0, 1, 0])
    est = estimate_handle(handle, _front(rng), 20, CAB.handle)
    a = grasp_candidates(est, handle, GRASP, CAB.handle.round_ratio)
    b = grasp_candidates(est, handle.copy(), GRASP, CAB.handle.round_ratio)
    assert [g.label for g in a] == [g.label for g in b]
    assert all(np.array_equal(x.position, y.position) and x.score == y.score for x, y in zip(a, b))
    i, j = G.sample_pairs(500, 1000, np.random.default_rng(0))
    assert len(i) == 1000 and (i < j).all() and j.max() < 500
    i, j = G.sample_pairs(20, 1000, np.random.default_rng(0))
    assert len(i) == 190  # all pairs of 20 points


def test_surface_normals_point_outward_and_flag_strays():
    rng = np.random.default_rng(18)
    d = rng.normal(size=(2000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    sphere = 0.02 * d
    pts = np.concatenate([sphere, [[0.5, 0.5, 0.5]]])
    normals, variation, usable = G.surface_normals(pts, 10, 40, 0.012)
    assert np.median(np.sum(normals[:-1] * d, axis=1)) > 0.95
    assert (variation[:-1] < 0.05).mean() > 0.9
    assert not usable[-1] and usable[:-1].all()


def test_paper_variants_keep_the_axis_aligned_grasps():
    for task in ("OpenCabinetDrawer", "OpenCabinetDoor"):
        assert CabinetPolicyConfig.load(task, "paper").grasp.sampler == "axis_aligned"


def test_unknown_sampler_is_refused_with_the_allowed_values():
    rng = np.random.default_rng(19)
    handle, _ = _bar(rng, [0, 1, 0])
    est = estimate_handle(handle, _front(rng), 20, CAB.handle)
    with pytest.raises(ValueError, match="allowed 'axis_aligned', 'antipodal'"):
        grasp_candidates(est, handle, dataclasses.replace(GRASP, sampler="random"), CAB.handle.round_ratio)
