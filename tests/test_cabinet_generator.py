"""Procedural cabinets and their splits: simulator-free checks of the geometry contract."""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from itertools import combinations

import numpy as np
import pytest

from az_manipulator.sim.objects import splits
from az_manipulator.sim.objects import cabinet
from az_manipulator.sim.objects.cabinet import generate_cabinet
from az_manipulator.sim.objects.export import export_partnet
from az_manipulator.sim.objects.spec import enclosing_half_extents as half_extents, link_poses

TOL = 1e-3  # allowed interpenetration, metres
ALL_ENTRIES = [e for kind in ("drawer", "door") for split in ("train", "test")
               for e in splits.cabinet_models(kind, split)]


@pytest.fixture(scope="module")
def specs():
    return {e.model_id: (e, splits.generate(e)) for e in ALL_ENTRIES}


# --------------------------------------------------------------------------------------------
# Geometry helpers
# --------------------------------------------------------------------------------------------
def oriented_box(part, link_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centre, rotation, half extents) of the part's enclosing box in the world."""
    m = link_pose @ part.pose.matrix()
    return m[:3, 3], m[:3, :3], half_extents(part.shape)


def world_aabb(part, link_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    centre, rot, half = oriented_box(part, link_pose)
    reach = np.abs(rot) @ half
    return centre - reach, centre + reach


def aabb_overlap(a, b) -> float:
    """Penetration depth of two AABBs (<= 0 when apart)."""
    return float(np.min(np.minimum(a[1], b[1]) - np.maximum(a[0], b[0])))


def obb_overlap(a, b) -> float:
    """Penetration depth of two oriented boxes by the separating-axis test (<= 0 when apart)."""
    (ca, ra, ha), (cb, rb, hb) = a, b
    edges = np.cross(ra.T[:, None, :], rb.T[None, :, :]).reshape(9, 3)
    axes = np.concatenate([ra.T, rb.T, edges])
    norms = np.linalg.norm(axes, axis=1)
    axes = axes[norms > 1e-9] / norms[norms > 1e-9, None]
    radii = np.abs(axes @ ra) @ ha + np.abs(axes @ rb) @ hb
    return float(np.min(radii - np.abs(axes @ (cb - ca))))


def box_overlap(a, b) -> float:
    """Penetration depth of two enclosing boxes: a cheap AABB check first, then the exact one."""
    def aabb(box):
        centre, rot, half = box
        reach = np.abs(rot) @ half
        return centre - reach, centre + reach

    coarse = aabb_overlap(aabb(a), aabb(b))
    return coarse if coarse <= TOL else min(coarse, obb_overlap(a, b))


def handle_parts(link):
    return [p for p in link.parts if "handle" in p.name]


def moving_links(spec):
    return spec.links[1:]


# --------------------------------------------------------------------------------------------
# Generator
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["drawer", "door"])
def test_same_arguments_give_identical_spec(kind):
    assert generate_cabinet(123, kind, 0.55, 2) == generate_cabinet(123, kind, 0.55, 2)
    assert generate_cabinet(123, kind, 0.55, 2) != generate_cabinet(124, kind, 0.55, 2)


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="drawer"):
        generate_cabinet(0, "fridge", 0.5, 1)
    with pytest.raises(ValueError):
        generate_cabinet(0, "door", 0.5, 0)
    with pytest.raises(ValueError):
        generate_cabinet(0, "drawer", 0.05, 1)


@pytest.mark.parametrize("model_id", [e.model_id for e in ALL_ENTRIES])
def test_model_is_a_valid_cabinet(specs, model_id):
    entry, spec = specs[model_id]
    spec.validate()
    assert spec.links[0].name == "body"
    assert spec.density == 500 and spec.friction == 1.0
    meta = spec.meta
    assert meta["category"] == "cabinet" and meta["kind"] == entry.kind
    assert meta["seed"] == entry.seed and meta["scale"] == entry.scale
    assert len(meta["target_links"]) == entry.num_target_links
    assert meta["target_joints"] == [spec.joint_of(n).name for n in meta["target_links"]]
    for name in meta["target_links"]:
        assert name.startswith(entry.kind)
    for link in moving_links(spec):
        assert handle_parts(link), f"{link.name} has no handle"
        assert link.name in meta["handle_styles"]


@pytest.mark.parametrize("model_id", [e.model_id for e in ALL_ENTRIES])
def test_joints(specs, model_id):
    _, spec = specs[model_id]
    for link in moving_links(spec):
        j = spec.joint_of(link.name)
        assert j.name == f"joint_{link.name}" and j.parent == "body" and j.lower == 0.0
        if link.name.startswith("drawer"):
            assert j.type == "prismatic" and j.axis == (-1.0, 0.0, 0.0)
            depth = max(world_aabb(p, np.eye(4))[1][0] for p in link.parts)
            assert 0.6 * depth - 1e-6 <= j.upper <= 0.9 * depth + 1e-6
        elif spec.meta["hinge_sides"][link.name] in ("left", "right"):
            assert j.type == "revolute" and j.axis in ((0.0, 0.0, 1.0), (0.0, 0.0, -1.0))
            assert np.pi / 2 <= j.upper <= np.pi
        else:  # hinged at its bottom (turns about -y) or top (+y) edge
            bottom = spec.meta["hinge_sides"][link.name] == "bottom"
            assert j.type == "revolute" and j.axis == ((0.0, -1.0, 0.0) if bottom else (0.0, 1.0, 0.0))
            lo, hi = cabinet.FLAP_RANGE_RAD["bottom" if bottom else "top"]
            assert lo <= j.upper <= hi


@pytest.mark.parametrize("model_id", [e.model_id for e in ALL_ENTRIES])
def test_body_size_and_placement(specs, model_id):
    entry, spec = specs[model_id]
    boxes = [world_aabb(p, np.eye(4)) for p in spec.links[0].parts]
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    assert np.linalg.norm(hi - lo) == pytest.approx(2.0 * entry.scale, rel=1e-6)
    assert lo[2] == pytest.approx(0.0, abs=1e-9)
    assert (lo[:2] + hi[:2]) == pytest.approx([0.0, 0.0], abs=1e-9)
    assert hi[2] <= 1.3 and hi[0] - lo[0] <= 0.65
    for part in spec.links[0].parts:
        if part.name.startswith(("frame", "shelf", "divider")):
            assert 0.015 - 1e-9 <= 2 * min(part.shape.half_size) <= 0.025 + 1e-9, part.name


@pytest.mark.parametrize("model_id", [e.model_id for e in ALL_ENTRIES])
def test_nothing_interpenetrates_at_rest(specs, model_id):
    _, spec = specs[model_id]
    poses = link_poses(spec)
    body = [world_aabb(p, poses["body"]) for p in spec.links[0].parts]
    links = {lk.name: [world_aabb(p, poses[lk.name]) for p in lk.parts] for lk in moving_links(spec)}
    for name, boxes in links.items():
        for a in boxes:
            assert max(aabb_overlap(a, b) for b in body) <= TOL, f"{name} hits the body"
    for (n1, b1), (n2, b2) in combinations(links.items(), 2):
        assert max(aabb_overlap(a, b) for a in b1 for b in b2) <= TOL, f"{n1} hits {n2}"


@pytest.mark.parametrize("model_id", [e.model_id for e in ALL_ENTRIES])
def test_opening_clears_the_body(specs, model_id):
    """Every door and drawer can travel its whole range without entering a body panel."""
    _, spec = specs[model_id]
    body_boxes = [oriented_box(p, np.eye(4)) for p in spec.links[0].parts]
    for link in moving_links(spec):
        j = spec.joint_of(link.name)
        for fraction in (0.25, 0.5, 0.75, 1.0):
            poses = link_poses(spec, {j.name: fraction * j.upper})
            for part in link.parts:
                moving = oriented_box(part, poses[link.name])
                depth = max(box_overlap(moving, body) for body in body_boxes)
                assert depth <= TOL, f"{link.name}/{part.name} enters the body at {fraction:.2f} of its range"


@pytest.mark.parametrize("model_id", [e.model_id for e in ALL_ENTRIES])
def test_handles_are_reachable_and_graspable(specs, model_id):
    _, spec = specs[model_id]
    poses = link_poses(spec)
    for link in moving_links(spec):
        handles = [world_aabb(p, poses[link.name]) for p in handle_parts(link)]
        assert max(h[1][2] for h in handles) < 1.4
        front = next(p for p in link.parts if p.name in ("drawer_front", "door_panel"))
        face_x = world_aabb(front, poses[link.name])[0][0]
        for part in handle_parts(link):
            lo, hi = world_aabb(part, poses[link.name])
            assert hi[0] <= face_x + 0.0011  # handles stand in front of the front
            if part.name in ("handle_bar", "handle_knob"):
                assert face_x - hi[0] >= 0.006 - 1e-9  # some room behind it, if only a fingertip's
            if part.name == "handle_bar":
                assert 0.06 - 1e-9 <= np.max(hi - lo) <= 0.30 + 1e-9
            if part.name == "handle_lip":
                assert face_x - lo[0] >= 0.025 - 1e-9  # a lip to pinch, not a few mm of plate


def test_layout_variety(specs):
    styles = {s for _, spec in specs.values() for s in spec.meta["handle_styles"].values()}
    assert styles == {"horizontal_bar", "vertical_bar", "knob", "edge_pull"}
    sides = [s for _, spec in specs.values() for s in spec.meta["hinge_sides"].values()]
    assert set(sides) == {"left", "right", "bottom", "top"}
    flaps = [s for s in sides if s in ("bottom", "top")]
    assert 0.04 <= len(flaps) / len(sides) <= 0.3, sides  # single doors that can turn so: a few
    assert all(not spec.meta["hinge_sides"] or e.kind == "door" or
               set(spec.meta["hinge_sides"].values()) <= {"left", "right"} for e, spec in specs.values())
    layouts = [spec.meta["layout"] for e, spec in specs.values() if e.kind == "drawer"]
    assert 0.1 <= layouts.count("table") / len(layouts) <= 0.45, layouts
    ranges = [spec.joint_of(n).upper for e, spec in specs.values() if e.kind == "door"
              for n in spec.meta["target_links"]]
    assert max(ranges) > 2.9 and min(ranges) < 1.8  # from cupboards to refrigerators
    for _, spec in specs.values():
        rows = spec.meta["rows"]
        if "doors2" in rows:
            assert set(spec.meta["hinge_sides"].values()) == {"left", "right"}


# --------------------------------------------------------------------------------------------
# Splits
# --------------------------------------------------------------------------------------------
def test_split_sizes_and_seeds():
    sizes = {(k, s): len(splits.cabinet_models(k, s)) for k in ("drawer", "door") for s in ("train", "test")}
    assert sizes == {("drawer", "train"): 25, ("door", "train"): 42, ("drawer", "test"): 10, ("door", "test"): 10}
    seeds = [e.seed for e in ALL_ENTRIES]
    ids = [e.model_id for e in ALL_ENTRIES]
    assert len(set(seeds)) == len(seeds) and len(set(ids)) == len(ids)
    assert splits.cabinet_models("door", "test")[7].model_id == "door-test-007"


def test_train_entries_follow_maniskill_info():
    from mani_skill import PACKAGE_ASSET_DIR

    for kind in ("drawer", "door"):
        path = PACKAGE_ASSET_DIR / "partnet_mobility" / "meta" / f"info_cabinet_{kind}_train.json"
        info = list(json.loads(path.read_text()).values())
        train = splits.cabinet_models(kind, "train")
        assert [(e.scale, e.num_target_links) for e in train] == [
            (i["scale"], i["num_target_links"]) for i in info]
        test = splits.cabinet_models(kind, "test")
        scales = [i["scale"] for i in info]
        assert all(min(scales) <= e.scale <= max(scales) for e in test)
        assert {e.num_target_links for e in test} <= {i["num_target_links"] for i in info}


def test_split_lookup_errors():
    with pytest.raises(ValueError, match="drawer"):
        splits.cabinet_models("chair", "train")
    with pytest.raises(ValueError, match="train"):
        splits.cabinet_models("door", "val")
    with pytest.raises(ValueError, match="drawer-train-003"):
        splits.get_model("drawer-train-999")
    with pytest.raises(ValueError):
        splits.get_model("nonsense")


def test_get_model_round_trip():
    for entry in ALL_ENTRIES:
        assert splits.get_model(entry.model_id) == entry
    with pytest.raises(Exception):
        entry.seed = 0  # frozen


# --------------------------------------------------------------------------------------------
# PartNet-Mobility export
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("model_id", ["drawer-train-002", "door-test-000"])
def test_export_partnet_layout(specs, model_id, tmp_path):
    _, spec = specs[model_id]
    urdf = export_partnet(spec, tmp_path)
    assert urdf == tmp_path / "mobility.urdf"
    root = ET.parse(urdf).getroot()
    links = [lk.get("name") for lk in root.findall("link")]
    joints = root.findall("joint")
    assert links[0] == "base"
    assert sorted(links[1:]) == sorted(f"link_{i}" for i in range(len(spec.links)))
    assert {j.get("name") for j in joints} == {"joint_body"} | {f"joint_{i}" for i in range(len(spec.joints))}
    assert sorted(j.get("type") for j in joints if j.get("name") != "joint_body") == sorted(
        j.type for j in spec.joints)
    visual_names = [v.get("name") for v in root.iter("visual")]
    assert sum("handle" in n for n in visual_names) == sum(len(handle_parts(lk)) for lk in spec.links)
    meshes = {m.get("filename") for m in root.iter("mesh")}
    assert all((tmp_path / m).is_file() for m in meshes)
    assert len(list((tmp_path / "textured_objs").glob("*.obj"))) == sum(len(lk.parts) for lk in spec.links)


def _handle_gap(link) -> float:
    """Clear space between the front and the back of a bar or knob (link frame, rest pose)."""
    front = next(p for p in link.parts if p.name in ("drawer_front", "door_panel"))
    face_x = world_aabb(front, np.eye(4))[0][0]
    grips = [world_aabb(p, np.eye(4)) for p in link.parts if p.name in ("handle_bar", "handle_knob")]
    return min(face_x - hi[0] for _, hi in grips) if grips else np.nan


def test_handles_range_from_close_to_the_front_to_a_finger_away(specs):
    gaps = np.array([_handle_gap(link) for _, spec in specs.values() for link in moving_links(spec)])
    gaps = gaps[np.isfinite(gaps)]
    assert (gaps < 0.02).mean() >= 0.3 and (gaps >= 0.025).mean() >= 0.3


@pytest.mark.parametrize("model_id", [e.model_id for e in ALL_ENTRIES if e.kind == "drawer"])
def test_tables_stand_on_legs_under_an_overhanging_top(specs, model_id):
    _, spec = specs[model_id]
    if spec.meta["layout"] != "table":
        pytest.skip("not a table")
    parts = {p.name: world_aabb(p, np.eye(4)) for p in spec.links[0].parts}
    top_lo, top_hi = parts["table_top"]
    legs = [parts[f"leg_{i}"] for i in range(4)]
    case_bottom = parts["frame_bottom"][0][2]
    assert all(lo[2] == pytest.approx(0.0) and hi[2] == pytest.approx(case_bottom) for lo, hi in legs)
    assert case_bottom >= 0.25  # leg room: nothing but legs under the drawers
    poses = link_poses(spec)
    for name in spec.meta["target_links"]:
        front = next(p for lk in spec.links if lk.name == name for p in lk.parts if p.name == "drawer_front")
        lo, hi = world_aabb(front, poses[name])
        assert hi[2] <= top_lo[2] + 1e-9  # under the top
    assert top_lo[0] < min(lo[0] for lo, _ in legs)  # the top reaches past the case's front


FLAP_DOORS = [(e.model_id, name) for e in ALL_ENTRIES if e.kind == "door"
              for name, side in splits.generate(e).meta["hinge_sides"].items() if side in ("bottom", "top")]


@pytest.mark.parametrize("model_id,name", FLAP_DOORS)
def test_flap_doors_have_their_handle_mid_free_edge_and_stay_off_the_floor(specs, model_id, name):
    """A door hinged at its bottom or top edge: the handle sits in the middle of the opposite
    edge (what tells a policy where the hinge is), and no part of it dips below the floor."""
    _, spec = specs[model_id]
    link = next(lk for lk in spec.links if lk.name == name)
    j = spec.joint_of(name)
    panel = next(p for p in link.parts if p.name == "door_panel")
    for fraction in (0.0, 0.25, 0.5, 0.75, 1.0):
        poses = link_poses(spec, {j.name: fraction * j.upper})
        assert min(world_aabb(p, poses[name])[0][2] for p in link.parts) >= -1e-9
    poses = link_poses(spec)
    lo, hi = world_aabb(panel, poses[name])
    handle = np.concatenate([world_aabb(p, poses[name]) for p in handle_parts(link)])
    centre = (handle.min(0) + handle.max(0)) / 2
    half_w, half_h = (hi[1] - lo[1]) / 2, (hi[2] - lo[2]) / 2
    across = abs(centre[1] - (lo[1] + hi[1]) / 2) / half_w
    up = (centre[2] - (lo[2] + hi[2]) / 2) / half_h
    assert across <= 0.1 + 1e-9  # within 5 % of the width of its middle
    assert (up >= 0.6) if spec.meta["hinge_sides"][name] == "bottom" else (up <= -0.6)


def test_flap_stream_leaves_every_other_part_as_it_was(monkeypatch):
    """Hinging a single door at its bottom or top draws from a stream of its own: with no flaps,
    each cabinet's other links come out part for part the same."""
    with_flaps = {e.model_id: splits.generate(e) for e in splits.cabinet_models("door", "test")}
    monkeypatch.setattr(cabinet, "FLAP_PROBABILITY", {"bottom": 0.0, "top": 0.0})
    changed = 0
    for e in splits.cabinet_models("door", "test"):
        flat, spec = splits.generate(e), with_flaps[e.model_id]
        flaps = {n for n, side in spec.meta["hinge_sides"].items() if side in ("bottom", "top")}
        changed += bool(flaps)
        assert [lk.name for lk in flat.links] == [lk.name for lk in spec.links]
        for a, b in zip(flat.links, spec.links):
            if a.name not in flaps:
                assert a == b, a.name
    assert changed >= 1


MOUNTED = [(e.model_id, name) for e in ALL_ENTRIES for name in splits.generate(e).meta["mounted_handles"]]


def test_some_bars_of_both_kinds_and_both_splits_sit_on_a_mount_plate():
    kinds = {(model_id.split("-")[0], model_id.split("-")[1]) for model_id, _ in MOUNTED}
    assert kinds == {(k, s) for k in ("drawer", "door") for s in ("train", "test")}


@pytest.mark.parametrize("model_id,name", MOUNTED)
def test_a_mount_plate_lies_nearly_flush_under_its_bar_and_runs_past_it(specs, model_id, name):
    """A bar on a mount: the plate is a handle part a few mm proud of the front, inside the
    front's face, longer than the bar's posts' span; the posts stand on it, the bar off it by
    the bar's own standoff (not less: the fingers still fit behind it)."""
    _, spec = specs[model_id]
    assert spec.meta["handle_styles"][name] in ("horizontal_bar", "vertical_bar")
    link = next(lk for lk in spec.links if lk.name == name)
    box = {p.name: world_aabb(p, np.eye(4)) for p in link.parts}
    front_lo, front_hi = box["drawer_front" if "drawer_front" in box else "door_panel"]
    plate_lo, plate_hi = box["handle_mount"]
    face_x = front_lo[0]
    proud = face_x - plate_lo[0]
    assert cabinet.MOUNT_PROUD_M[0] - 1e-9 <= proud <= cabinet.MOUNT_PROUD_M[1] + 1e-9
    assert plate_hi[0] == pytest.approx(face_x + 0.001)
    assert np.all(plate_lo[1:] >= front_lo[1:] - 1e-9) and np.all(plate_hi[1:] <= front_hi[1:] + 1e-9)
    posts = [box[n] for n in box if n.startswith("handle_post_")]
    along = int(np.argmax(np.ptp([(lo + hi) / 2 for lo, hi in posts], axis=0)))
    span = max(hi[along] for _, hi in posts) - min(lo[along] for lo, _ in posts)
    assert plate_hi[along] - plate_lo[along] > span
    assert all(hi[0] == pytest.approx(plate_lo[0] + 0.001) for _, hi in posts)  # 1 mm into the plate
    assert plate_lo[0] - box["handle_bar"][1][0] >= cabinet.LOW_STANDOFF_M[0] - 1e-9


def test_mount_stream_leaves_every_other_part_as_it_was(monkeypatch):
    """Mount plates draw from a stream of their own: with none, every unmounted link comes out
    part for part the same, and a mounted one differs only by its bar and posts moved out by the
    plate's proud and the plate itself."""
    entries = splits.cabinet_models("drawer", "test") + splits.cabinet_models("door", "test")
    mounted = {e.model_id: splits.generate(e) for e in entries}
    monkeypatch.setattr(cabinet, "MOUNT_PROBABILITY", 0.0)
    changed = 0
    for e in entries:
        bare, spec = splits.generate(e), mounted[e.model_id]
        assert bare.meta["mounted_handles"] == []
        for a, b in zip(bare.links, spec.links, strict=True):
            if a.name not in spec.meta["mounted_handles"]:
                assert a == b, a.name
                continue
            changed += 1
            plate = next(p for p in b.parts if p.name == "handle_mount")
            proud = (plate.pose.p[0] + plate.shape.half_size[0] - 0.001) - (plate.pose.p[0] - plate.shape.half_size[0])
            for pa, pb in zip(a.parts, [p for p in b.parts if p is not plate], strict=True):
                if pa.name == "handle_bar" or pa.name.startswith("handle_post_"):
                    assert pa.shape == pb.shape
                    np.testing.assert_allclose(np.subtract(pa.pose.p, pb.pose.p), (proud, 0.0, 0.0), atol=1e-12)
                else:
                    assert pa == pb, pa.name
    assert changed >= 2
