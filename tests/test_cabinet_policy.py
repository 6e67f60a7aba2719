"""The cabinet policies on synthetic observations (no simulator), plus one short sim check."""
import numpy as np
import pytest

from az_manipulator.behavior import render_tree
import obs_builders
from task_checks import play_episode
from az_manipulator.obs_format import ObservationError
from az_manipulator.config import load_yaml, variant_path
from az_manipulator.policies.cabinet import opening as O
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.opening_behaviours import (PullDrawerByBase, PullDrawerWholeBody, PushDoorArc,
                                                                PushDoorByBase, SwingDoorArc, SwingDoorByBase)
from az_manipulator.policies.cabinet.policy import OpenCabinetDoorPolicy, OpenCabinetDrawerPolicy

DRAWER, DOOR = "OpenCabinetDrawer-v0", "OpenCabinetDoor-v0"
START_Q = np.r_[1e-4, [0, 0, 0, -1.5, 0, 3, 0.78], 0.02, 0.02]  # height, arm, fingers


def agent_vector(base=(-1.6, 0.8, 0.0)) -> np.ndarray:
    return obs_builders.agent_vector("single", base, START_Q)


def front_points(rng, x=-0.25, y=(-0.3, 0.3), z=(0.3, 0.6), n=400) -> np.ndarray:
    return np.column_stack([np.full(n, x), rng.uniform(*y, n), rng.uniform(*z, n)])


def bar_points(rng, x=-0.29, y=(-0.08, 0.08), z=0.45, r=0.006, n=60) -> np.ndarray:
    """A horizontal bar's front half, seen from -x."""
    t = rng.uniform(-np.pi / 2, np.pi / 2, n)
    return np.column_stack([x + r - r * np.cos(t), rng.uniform(*y, n), z + r * np.sin(t)])


def cabinet_obs(rng, handle=True, link=True, n_background=2000) -> dict:
    parts = [rng.uniform(-2, 2, (n_background, 3))]
    seg = [np.zeros((n_background, 3), bool)]
    if link:
        f = front_points(rng)
        parts.append(f)
        s = np.zeros((len(f), 3), bool)
        s[:, 1] = True
        seg.append(s)
    if handle:
        h = bar_points(rng)
        parts.append(h)
        s = np.zeros((len(h), 3), bool)
        s[:, 0] = s[:, 1] = True  # the handle is part of the target link
        seg.append(s)
    xyz = np.concatenate(parts).astype(np.float32)
    return {"agent": agent_vector(), "pointcloud": {"xyz": xyz, "rgb": np.zeros_like(xyz),
                                                    "seg": np.concatenate(seg)}}


@pytest.fixture(scope="module")
def drawer_policy():
    return OpenCabinetDrawerPolicy(DRAWER)


@pytest.mark.parametrize("cls,env", [(OpenCabinetDrawerPolicy, DRAWER), (OpenCabinetDoorPolicy, DOOR)])
@pytest.mark.parametrize("variant", ["default", "paper"])
def test_tree_builds_and_renders(tmp_path, cls, env, variant):
    p = cls(env, config=variant)
    assert p.cfg.variant == variant
    out = render_tree(p.runner, tmp_path / "tree.png", use_dot=False)
    assert out.exists() and out.stat().st_size > 1000
    names = {n.name for n in p.runner.root.iterate()}
    assert {"FindHandle", "PreGrasp", "Grasp", "CloseGripper"} <= names
    assert ("PullOpen" if cls is OpenCabinetDrawerPolicy else "SwingOpen") in names


def test_config_accepts_a_loaded_dataclass():
    cfg = CabinetPolicyConfig.load("OpenCabinetDrawer", "paper")
    p = OpenCabinetDrawerPolicy(DRAWER, config=cfg)
    assert p.cfg is cfg and p.cfg.drawer.pull == "base"
    with pytest.raises(ValueError, match="variant"):
        OpenCabinetDrawerPolicy(DRAWER, config="fastest")


@pytest.mark.parametrize("env,variant,classes", [
    (DRAWER, "default", {PullDrawerWholeBody}), (DRAWER, "paper", {PullDrawerByBase}),
    (DOOR, "default", {SwingDoorArc, PushDoorArc}), (DOOR, "paper", {SwingDoorByBase, PushDoorByBase})])
def test_the_seed_motions_are_their_own_classes_chosen_by_the_config(env, variant, classes):
    cls = OpenCabinetDrawerPolicy if env == DRAWER else OpenCabinetDoorPolicy
    p = cls(env, config=variant)
    kinds = {type(n) for n in p.runner.root.iterate()}
    every = {PullDrawerByBase, PullDrawerWholeBody, SwingDoorArc, SwingDoorByBase, PushDoorArc, PushDoorByBase}
    assert kinds & every == classes
    if env == DOOR:  # the seed's door always pries after swinging: two pushes; ours one
        names = sorted(n.name for n in p.runner.root.iterate() if n.name.startswith("PushDoor"))
        assert names == (["PushDoor", "PushDoorPry"] if variant == "paper" else ["PushDoor"])


@pytest.mark.parametrize("section,key,bad", [("drawer", "pull", "arm"), ("door", "swing", "diagonal"),
                                             ("door", "push", True), ("grasp", "style", "claw"),
                                             ("door", "pinch_pace", "fast")])
def test_a_bad_variant_choice_names_the_value_and_the_allowed_ones(tmp_path, section, key, bad):
    task = "OpenCabinetDrawer" if section == "drawer" else "OpenCabinetDoor"
    data = load_yaml(variant_path(task, "default"))
    data[section][key] = bad
    path = tmp_path / "bad.yaml"
    path.write_text(__import__("yaml").safe_dump(data))
    with pytest.raises(ValueError, match=rf"{section}\.{key}: {bad!r} is not one of \["):
        CabinetPolicyConfig.load(task, str(path))


@pytest.mark.parametrize("cls,env,variant", [(OpenCabinetDrawerPolicy, DRAWER, "paper"),
                                             (OpenCabinetDrawerPolicy, DRAWER, "default"),
                                             (OpenCabinetDoorPolicy, DOOR, "paper"),
                                             (OpenCabinetDoorPolicy, DOOR, "default")])
def test_empty_handle_mask_waits_without_exception(cls, env, variant):
    """No handle seen: the tree waits in FindHandle, the robot still until it decides to look
    closer (drawer and door, either variant)."""
    p = cls(env, config=variant)
    p.reset()
    rng = np.random.default_rng(0)
    for _ in range(p.cfg.look.wait_steps):
        a = p.act(cabinet_obs(rng, handle=False))
        assert a.shape == (13,) and np.all(np.isfinite(a))
        assert np.allclose(a[:11], 0.0, atol=1e-6)  # holds still
    assert p.behavior_state.endswith("FindHandle")
    assert p.episode.handle is None


def test_handle_seen_then_the_tree_moves_on(drawer_policy):
    p = drawer_policy
    p.reset()
    rng = np.random.default_rng(1)
    for _ in range(12):  # ready after 10 steps in view (or 50 merged points)
        p.act(cabinet_obs(rng))
    assert p.episode.handle is not None and p.episode.handle.ready
    assert "PreGrasp" in p.behavior_state
    g = p.episode.grasps[0]
    assert np.allclose(g.closing_axis, [0, 0, 1])  # a horizontal bar: fingers close vertically
    assert abs(g.position[2] - 0.45) < 0.01 and abs(g.position[1]) < 0.02
    assert -0.29 < g.position[0] < -0.25  # behind the bar's front, in front of the face


def test_nans_in_the_cloud_raise_nothing(drawer_policy):
    p = drawer_policy
    p.reset()
    rng = np.random.default_rng(2)
    for i in range(12):
        obs = cabinet_obs(rng)
        xyz = obs["pointcloud"]["xyz"]
        xyz[rng.random(len(xyz)) < 0.3] = np.nan  # a third of the points, masked ones included
        xyz[-3:] = np.inf
        a = p.act(obs)
        assert np.all(np.isfinite(a))
    assert p.episode.handle is not None and np.all(np.isfinite(p.episode.handle.centroid))


def test_rgbd_observation_is_a_clear_error_at_the_first_call():
    p = OpenCabinetDoorPolicy(DOOR)
    with pytest.raises(ObservationError, match="pointcloud"):
        p.act({"agent": agent_vector(), "rgbd": {"rgb": np.zeros((160, 400, 3)), "depth": np.zeros((160, 400))}})


def test_failure_reason_names_the_failing_node(drawer_policy):
    p = drawer_policy
    p.reset()
    rng = np.random.default_rng(3)
    budget = p.cfg.handle.never_seen_steps
    for _ in range(budget + 2):
        p.act(cabinet_obs(rng, handle=False))
    assert p.failure_reason is not None and "FindHandle" in p.failure_reason


def test_hinge_is_on_the_edge_away_from_the_handle():
    rng = np.random.default_rng(4)
    panel = front_points(rng, y=(-0.2, 0.25))
    handle_near_high_y = np.array([-0.29, 0.2, 0.45])
    h = O.estimate_hinge(panel, handle_near_high_y, -0.25, 0.02)
    assert h.open_sign == 1.0 and h.y_m == pytest.approx(-0.2, abs=0.01)  # right hinge: about +z
    h = O.estimate_hinge(panel, np.array([-0.29, -0.17, 0.45]), -0.25, 0.02)
    assert h.open_sign == -1.0 and h.y_m == pytest.approx(0.25, abs=0.01)
    # a panel turned by 0.5 rad about that hinge reads 0.5 rad open
    closed = O.panel_direction(panel, h, 0.1)
    for angle in (0.5, 1.6, 2.0):
        turned = O.rotate_about_hinge(panel, h, angle)
        assert O.door_angle(turned, h, closed, 0.1) == pytest.approx(angle, abs=0.02)
    # seen from its back when wide open (2 cm behind the front face): the same angle
    back = O.rotate_about_hinge(panel + np.array([0.02, 0.0, 0.0]), h, 1.6)
    assert O.door_angle(back, h, closed, 0.1) == pytest.approx(1.6, abs=0.02)


@pytest.mark.sim
def test_drawer_policy_opens_a_test_drawer():
    gym = pytest.importorskip("gymnasium")
    import az_manipulator  # noqa: F401  (registers the tasks)

    env = gym.make(DRAWER, split="test", camera_size=(200, 80))
    try:
        p = OpenCabinetDrawerPolicy(DRAWER)
        info = play_episode(env, p)
        assert info["success"], (info["open_fraction"], p.behavior_state, p.failure_reason)
    finally:
        env.close()



@pytest.mark.sim
def test_door_policy_opens_a_bottom_hinged_door():
    """door-test-007 is hinged at its bottom edge: the tree reads a horizontal hinge from the
    handle in the middle of the top edge and swings the door down to its limit."""
    gym = pytest.importorskip("gymnasium")
    import az_manipulator  # noqa: F401  (registers the tasks)
    from az_manipulator.sim.objects import splits

    assert splits.generate(splits.get_model("door-test-007")).meta["hinge_sides"]["door_0"] == "bottom"
    env = gym.make(DOOR, split="test", model_id="door-test-007", camera_size=(200, 80))
    try:
        p = OpenCabinetDoorPolicy(DOOR)
        info = play_episode(env, p)
        h = p.episode.hinge
        assert h is not None and h.axis == "y" and h.open_sign == -1.0, h
        assert info["success"], (info["open_fraction"], p.behavior_state, p.failure_reason)
    finally:
        env.close()
