"""Procedural chairs and buckets (PushChair / MoveBucket objects) and their model registry."""
import numpy as np
import pytest

from az_manipulator.sim.objects import dual_arm_splits as reg
from az_manipulator.sim.objects.bucket import GRIPPER_OPENING, generate_bucket, rim_style_of
from az_manipulator.sim.objects.chair import generate_chair, link_poses, spec_bounds
from az_manipulator.sim.objects.export import export_partnet
from az_manipulator.sim.objects.spec import Cylinder, Sphere
from az_manipulator.sim.single import only

ALL_CHAIRS = reg.chair_models("train") + reg.chair_models("test")
ALL_BUCKETS = reg.bucket_models("train") + reg.bucket_models("test")


# --------------------------------------------------------------------------------------------
# Registry
# --------------------------------------------------------------------------------------------
def test_split_sizes_ids_and_disjoint_seeds():
    assert len(reg.chair_models("train")) == 26 and len(reg.chair_models("test")) == 10
    assert len(reg.bucket_models("train")) == 29 and len(reg.bucket_models("test")) == 10
    assert reg.chair_models("train")[3].model_id == "chair-train-003"
    for models in (ALL_CHAIRS, ALL_BUCKETS):
        seeds = [m.seed for m in models]
        assert len(set(seeds)) == len(seeds)
    assert not {m.seed for m in ALL_CHAIRS} & {m.seed for m in ALL_BUCKETS}
    assert all(m.scale == 0.8 for m in ALL_CHAIRS)
    assert {m.scale for m in ALL_BUCKETS} <= {0.3, 0.35}
    assert reg.chair_models("train") == reg.chair_models("train")  # deterministic


def test_lookup_and_bad_names_raise():
    entry = reg.get_dual_model("bucket-test-004")
    assert entry.kind == "bucket" and entry.model_id == "bucket-test-004"
    assert reg.generate_dual(entry).meta["category"] == "bucket"
    with pytest.raises(ValueError, match="chair-train-000"):
        reg.get_dual_model("chair-train-999")
    with pytest.raises(ValueError, match="train"):
        reg.chair_models("val")
    with pytest.raises(ValueError, match="test"):
        reg.bucket_models("validation")


# --------------------------------------------------------------------------------------------
# Chairs
# --------------------------------------------------------------------------------------------
def test_chair_generator_is_deterministic_and_varied():
    assert generate_chair(5) == generate_chair(5)
    assert generate_chair(5) != generate_chair(6)
    styles = {reg.generate_dual(m).meta["backrest_style"] for m in ALL_CHAIRS}
    arms = {reg.generate_dual(m).meta["armrests"] for m in ALL_CHAIRS}
    assert len(styles) >= 3 and arms == {True, False}


@pytest.mark.parametrize("entry", ALL_CHAIRS, ids=lambda e: e.model_id)
def test_chair_is_a_realistic_swivel_chair(entry):
    spec = reg.generate_dual(entry)
    m = spec.meta
    assert spec.links[0].name == m["base_link"] == "base"
    assert spec.density == 200 and spec.friction == 0.1
    lo, hi = spec_bounds(spec, collision_only=False)
    assert np.linalg.norm(hi - lo) == pytest.approx(2.0 * entry.scale, rel=1e-6)  # PartNet normalisation
    assert lo[2] == pytest.approx(0.0, abs=1e-9)
    assert 1.05 <= m["height"] <= 1.35 and 0.42 <= m["seat_height"] <= 0.6
    assert 0.6 <= hi[0] - lo[0] <= 0.9 and 0.6 <= hi[1] - lo[1] <= 0.9
    joints = {j.name: j for j in spec.joints}
    seat = joints[m["seat_joint"]]
    assert seat.type == "continuous" and seat.axis == (0.0, 0.0, 1.0) and seat.parent == "base"
    assert len(m["caster_swivel_joints"]) == 5 and len(m["wheel_joints"]) == 5
    for name in m["caster_swivel_joints"]:
        assert joints[name].type == "continuous" and joints[name].axis == (0.0, 0.0, 1.0)
    for name, link in zip(m["wheel_joints"], m["wheel_links"]):
        j = joints[name]
        assert j.type == "continuous" and j.axis[2] == 0.0 and j.child == link
        parts = spec.link(link).parts
        assert parts and all("wheel" in p.name and p.friction == 1.0 for p in parts)
        assert any(p.visual and isinstance(p.shape, Cylinder) for p in parts)
        (contact,) = [p for p in parts if p.collision]  # a point contact: the caster swivels freely
        assert isinstance(contact.shape, Sphere)
    assert joints["backrest_mount"].type == "fixed" and m["backrest_link"] == "backrest"
    # the seat faces +x: the backrest sits behind (on -x of) the column
    back = link_poses(spec)["backrest"]
    assert back.p[0] < -0.15


def test_chair_scale_multiplies_the_normalised_model():
    a, b = generate_chair(3, 1.0), generate_chair(3, 0.8)
    assert b.meta["height"] == pytest.approx(0.8 * a.meta["height"])
    lo, hi = spec_bounds(a, collision_only=False)
    assert np.linalg.norm(hi - lo) == pytest.approx(2.0)


# --------------------------------------------------------------------------------------------
# Buckets
# --------------------------------------------------------------------------------------------
def test_bucket_generator_is_deterministic():
    assert generate_bucket(8) == generate_bucket(8)
    assert generate_bucket(8) != generate_bucket(10)


@pytest.mark.parametrize("split", reg.SPLITS)
def test_about_half_the_rims_are_graspable_in_each_split(split):
    models = reg.bucket_models(split)
    graspable = [reg.generate_dual(m).meta["graspable"] for m in models]
    assert abs(sum(graspable) - len(models) / 2) <= 1
    assert all(g == (rim_style_of(m.seed) == "thin_lip") for g, m in zip(graspable, models))


@pytest.mark.parametrize("entry", ALL_BUCKETS, ids=lambda e: e.model_id)
def test_bucket_is_a_real_bucket(entry):
    spec = reg.generate_dual(entry)
    m = spec.meta
    assert spec.density == 1000 and spec.friction == 0.5
    assert [lk.name for lk in spec.links] == ["body", "handle"]
    assert 0.25 <= m["rim_height"] <= 0.40
    assert 0.25 <= m["outer_diameter"] <= 0.45
    assert m["inner_radius_bottom"] > 0.05 + 0.015  # the ball fits with room to spare
    if m["graspable"]:
        assert m["rim_thickness"] <= 0.025 < GRIPPER_OPENING
    else:
        assert m["rim_thickness"] >= 0.09
    walls = [p for p in spec.link("body").parts if p.name.startswith("bucket_wall_")]
    assert 16 <= len(walls) <= 24
    (joint,) = spec.joints
    assert joint.type == "revolute" and joint.name == m["handle_joint"] and joint.axis == (0.0, 1.0, 0.0)
    assert (joint.lower, joint.upper) == pytest.approx((-np.pi / 2, np.pi / 2))
    assert joint.origin.p[:2] == (0.0, 0.0)  # the axis runs through both pivots
    lo, hi = spec_bounds(spec, links=["body"])
    assert np.allclose(m["body_bbox"], [lo, hi])
    assert lo[2] == pytest.approx(0.0, abs=2e-3)


def test_generated_objects_export_to_partnet_layout(tmp_path):
    for spec in (generate_chair(1, 1.0), generate_bucket(2, 1.0)):
        urdf = export_partnet(spec, tmp_path / spec.name)
        text = urdf.read_text()
        assert '<link name="base"/>' in text and "textured_objs/" in text
    assert 'name="wheel' in (tmp_path / "chair_1" / "mobility.urdf").read_text()


# --------------------------------------------------------------------------------------------
# Physics in a plain scene (no robot): every object rests; chairs roll and tip; balls stay in
# --------------------------------------------------------------------------------------------
def _plain_scene():
    import sapien
    import sapien.physx as physx
    from mani_skill.envs.scene import ManiSkillScene
    from mani_skill.envs.utils.system.backend import parse_sim_and_render_backend
    from mani_skill.utils.building.ground import build_ground
    from mani_skill.utils.structs.types import SimConfig

    physx.set_body_config(solver_position_iterations=15, solver_velocity_iterations=1, sleep_threshold=0.005)
    physx.set_shape_config(contact_offset=0.02, rest_offset=0.0)
    scene = ManiSkillScene([sapien.Scene([physx.PhysxCpuSystem()])], sim_config=SimConfig(sim_freq=500),
                           backend=parse_sim_and_render_backend("physx_cpu", "none"))
    scene.px.timestep = 1 / 500
    build_ground(scene)
    return scene


def _build(scene, spec, name, xy, friction=0.0, damping=0.0):
    """The spec at ``xy``, lowest point on the floor, casters' joints at the given dynamics."""
    import sapien

    from az_manipulator.sim.objects.builder import build_articulation

    seat = spec.meta.get("seat_joint")
    jf = {j.name: 0.1 if j.name == seat else friction for j in spec.movable_joints()}
    jd = {j.name: 10.0 if j.name == seat else damping for j in spec.movable_joints()}
    art = build_articulation(scene, spec, name, fix_root=False)
    for j in art.get_active_joints():  # the builders apply no joint friction: set it here, as the tasks do
        only(j).set_friction(jf[j.name])
        only(j).set_drive_properties(0.0, jd[j.name])
    a = only(art)
    start = spec.meta.get("initial_qpos", {})
    lows = [only(j).limit[0][0] for j in art.get_active_joints()]
    a.set_qpos(np.array([start.get(j.name, lo if np.isfinite(lo) else 0.0)
                         for j, lo in zip(art.get_active_joints(), lows)]))
    a.set_root_pose(sapien.Pose([xy[0], xy[1], -spec_bounds(spec)[0][2]]))
    return a


def _ball(scene, name, p):
    import sapien
    import sapien.physx as physx

    b = scene.create_actor_builder()
    b.add_sphere_collision(radius=0.05, density=1000, material=physx.PhysxMaterial(0.5, 0.5, 0.0))
    b.initial_pose = sapien.Pose(p)
    return only(b.build(name=name))


def _tilt_deg(pose):
    return float(np.degrees(np.arccos(np.clip(pose.to_transformation_matrix()[2, 2], -1, 1))))


@pytest.mark.sim
def test_every_chair_and_bucket_rests_still_for_two_seconds():
    scene = _plain_scene()
    objects, balls = [], []
    for i, entry in enumerate(ALL_CHAIRS + ALL_BUCKETS):
        spec = reg.generate_dual(entry)
        xy = (2.0 * (i % 9), 2.0 * (i // 9))
        objects.append((entry, spec, _build(scene, spec, entry.model_id, xy)))
        if entry.kind == "bucket":
            balls.append((len(objects) - 1, _ball(scene, f"ball{i}", [*xy, spec.meta["rim_height"] + 0.06])))
    for _ in range(250):  # the balls drop in
        scene.step()
    start = [a.get_root_pose() for _, _, a in objects]
    for _ in range(1000):  # 2 s
        scene.step()
    for (entry, spec, a), p0 in zip(objects, start):
        p1 = a.get_root_pose()
        assert np.linalg.norm(p1.p - p0.p) < 0.01, entry.model_id
        assert _tilt_deg(p1) < 1.0, entry.model_id
    for k, ball in balls:
        entry, spec, a = objects[k]
        local = (a.get_root_pose().inv() * ball.pose).p
        lo, hi = np.asarray(spec.meta["body_bbox"])
        assert np.all(local > lo) and np.all(local < hi), entry.model_id
        assert local[2] == pytest.approx(spec.meta["floor_height"] + 0.05, abs=0.01)


def _push(entry, force, height, friction, damping, steps=500):
    """Push the chair along +x for ``steps`` physics steps; returns (displacement, largest tilt in degrees)."""
    scene = _plain_scene()
    spec = reg.generate_dual(entry)
    a = _build(scene, spec, "chair", (0.0, 0.0), friction=friction, damping=damping)
    for _ in range(50):
        scene.step()
    p0 = a.get_root_pose().p.copy()
    links = {lk.name.split("chair_")[-1]: lk for lk in a.links}
    link = links["backrest"] if height == "high" else links["seat"]
    max_tilt = 0.0
    for _ in range(steps):
        point = link.entity_pose.p + (np.array([0, 0, 0.4]) if height == "high" else 0)
        link.add_force_at_point(np.array([force, 0.0, 0.0]), point)
        scene.step()
        max_tilt = max(max_tilt, _tilt_deg(a.get_root_pose()))
    return a.get_root_pose().p - p0, max_tilt


@pytest.mark.sim
@pytest.mark.parametrize("entry", ALL_CHAIRS[:36:12], ids=lambda e: e.model_id)
def test_chair_rolls_when_pushed_and_tips_when_pushed_high_and_hard(entry):
    # Free casters (joint damping 0): a light push at seat height rolls it, upright.
    moved, tilt = _push(entry, 15.0, "low", friction=0.05, damping=0.0)
    assert moved[0] > 0.3 and abs(moved[1]) < 0.2 and tilt < 5
    # The contract's stiffest casters (friction 0.1, damping 0.5 on 3 cm wheels) still give way
    # to a firm push at seat height without tipping the chair.
    moved, tilt = _push(entry, 70.0, "low", friction=0.1, damping=0.5)
    assert moved[0] > 0.15 and tilt < 5
    # Pushed high and hard it falls over.
    moved, tilt = _push(entry, 80.0, "high", friction=0.05, damping=0.25)
    assert tilt > 45


@pytest.mark.sim
@pytest.mark.parametrize("entry", [ALL_BUCKETS[0], ALL_BUCKETS[1]], ids=lambda e: e.model_id)
def test_ball_stays_in_a_carried_tilted_bucket(entry):
    scene = _plain_scene()
    spec = reg.generate_dual(entry)
    a = _build(scene, spec, "bucket", (0.0, 0.0))
    ball = _ball(scene, "ball", [0.0, 0.0, spec.meta["rim_height"] + 0.06])
    for _ in range(300):
        scene.step()
    for i in range(750):  # lift and tilt ~25 degrees for 0.75 s, then carry sideways
        ramp = min(1.0, i / 100)
        lifting = i < 375
        a.set_root_linear_velocity(np.array([0.3, 0.0, 0.25 if lifting else 0.0]) * ramp)
        a.set_root_angular_velocity(np.array([0.0, 0.7 if lifting else 0.0, 0.0]) * ramp)
        scene.step()
    assert _tilt_deg(a.get_root_pose()) > 15
    local = (a.get_root_pose().inv() * ball.pose).p
    lo, hi = np.asarray(spec.meta["body_bbox"])
    assert np.all(local > lo) and np.all(local < hi)
