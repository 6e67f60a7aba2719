"""The PushChair policy on synthetic and recorded observations (no simulator), plus one short
sim check."""
import numpy as np
import py_trees
import pytest

import obs_builders
from az_manipulator.obs_format import ObservationError
from az_manipulator.perception.fixtures import fixture_paths, load_fixture
from az_manipulator.control.base_velocity import speed_towards, velocity_target, yaw_target
from az_manipulator.perception.objects import object_points
from az_manipulator.planar import heading, to_robot, to_world
from az_manipulator.policies.chair.config import PushChairConfig
from az_manipulator.policies.chair.perception import ChairView, seat_estimate
from az_manipulator.policies.chair.policy import PushChairPolicy
from az_manipulator.policies.chair.tracking import ChairTracker

ENV = "PushChair-v0"
START_Q = np.r_[0.9, np.tile(np.r_[[0, 0, 0, -1.5, 0, 3, 0.78], 0.02, 0.02], 2)]  # height, both arms


def agent_vector(base=(-1.9, 0.25, -0.4)) -> np.ndarray:
    return obs_builders.agent_vector("dual", base, START_Q)


def cloud(points: np.ndarray, robot: np.ndarray | None = None) -> dict:
    robot = np.zeros((0, 3)) if robot is None else robot
    xyz = np.concatenate([points, robot]).astype(np.float32)
    seg = np.zeros((len(xyz), 1), bool)
    seg[len(points):, 0] = True
    return {"xyz": xyz, "rgb": np.zeros_like(xyz), "seg": seg}


def seat_face(q, turn=0.3, centre_ahead=0.62, width=0.5, depth=0.48, z=0.5, cut_x=0.42, step=0.01) -> np.ndarray:
    """A seat's top face in the world, turned by ``turn`` relative to the robot at ``q``, cut off
    where the cameras' view ends (robot-frame x below ``cut_x``)."""
    u, v = np.meshgrid(np.arange(-depth / 2, depth / 2, step), np.arange(-width / 2, width / 2, step))
    local = np.column_stack([u.ravel(), v.ravel()])
    c, s = np.cos(turn), np.sin(turn)
    rel = local @ np.array([[c, s], [-s, c]]) + np.array([centre_ahead, 0.0])
    rel = rel[rel[:, 0] > cut_x]
    world = to_world(q, rel)
    return np.column_stack([world, np.full(len(world), z)])


@pytest.fixture(scope="module")
def policy():
    return PushChairPolicy(ENV)


@pytest.mark.parametrize("variant", ["default", "paper"])
def test_trees_build_and_read_like_the_paper(variant):
    p = PushChairPolicy(ENV, config=variant)
    names = {n.name for n in p.runner.root.iterate()}
    assert {"SeeChair", "HugPosture", "Engage", "Carry", "HoldPlaced", "GaveUp"} <= names
    assert ("BackOff" in names) == (variant == "default")  # the paper nudges while still hugging
    assert ("GoBehind" in names) == (variant == "default")  # go_behind.when: never leaves it out
    assert p.hug_postures, "the hug posture must have a dual-arm IK solution"
    assert "PushChair" in py_trees.display.ascii_tree(p.runner.root)


def test_literal_fields_choose_the_classes():
    from az_manipulator.policies.chair.behaviours import ChairPlaced, ChairPlacedAndFree, TurnAndWatchCarry

    leaves = {v: {n.name: type(n) for n in PushChairPolicy(ENV, config=v).runner.root.iterate()}
              for v in ("default", "paper")}
    assert leaves["default"]["Carry"] is TurnAndWatchCarry and leaves["paper"]["Carry"] is not TurnAndWatchCarry
    assert leaves["default"]["ChairPlaced"] is ChairPlacedAndFree and leaves["paper"]["ChairPlaced"] is ChairPlaced


@pytest.mark.parametrize("section, key", [("carry", "method"), ("settle", "finish"), ("go_behind", "when")])
def test_a_bad_choice_is_refused_naming_the_allowed_ones(tmp_path, section, key):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"base: default\n{section}:\n  {key}: sometimes\n")
    with pytest.raises(ValueError, match=rf"{section}\.{key}: 'sometimes' is not one of \["):
        PushChairConfig.load(str(bad))


def test_config_is_typed_and_named():
    cfg = PushChairConfig.load("default")
    assert cfg.variant == "default" and cfg.belief.sources == ["frame", "seat"]
    assert PushChairConfig.load("paper").control.yaw_kp is None  # the paper's gains
    with pytest.raises(ValueError):
        PushChairConfig.load("nonsense")


@pytest.mark.parametrize("points", [np.zeros((0, 3)), np.full((500, 3), np.nan), np.full((50, 3), np.inf)])
def test_empty_or_invalid_clouds_never_raise(policy, points):
    policy.reset()
    obs = {"agent": agent_vector(), "pointcloud": cloud(points)}
    for _ in range(3):
        action = policy.act(obs)
        assert action.shape == (22,) and np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1)
    assert "SeeChair" in policy.behavior_state
    assert policy.failure_reason


def test_unseen_chair_holds_still_and_says_so(policy):
    policy.reset()
    obs = {"agent": agent_vector(), "pointcloud": cloud(np.zeros((0, 3)))}
    for _ in range(policy.cfg.budgets.see_steps + 2):
        action = policy.act(obs)
    assert np.allclose(action[:11], 0, atol=1e-6) and np.allclose(action[13:20], 0, atol=1e-6)
    assert "SeeChair" in policy.failure_reason


def test_rgbd_observation_raises_at_first_call():
    p = PushChairPolicy(ENV)
    with pytest.raises(ObservationError):
        p.act({"agent": agent_vector(), "rgb": np.zeros((3, 160, 400, 3)), "depth": np.zeros((3, 160, 400))})


def test_robot_points_are_not_the_chair():
    q = np.r_[0.0, 0.0, 0.0, 0.9, np.zeros(18)]
    robot = np.column_stack([np.full(300, 0.5), np.linspace(-0.3, 0.3, 300), np.full(300, 0.5)])
    pts = object_points({"pointcloud": cloud(np.zeros((0, 3)), robot)}, q[:2], PushChairConfig.load().perception)
    assert len(pts) == 0


@pytest.mark.parametrize("turn", [-0.35, 0.0, 0.25])
def test_seat_view_finds_the_root_behind_the_front_edge(turn):
    """The seat face, cut off by the camera on the robot's side, still gives the seat's turn and
    the chair's root (front_to_root behind the front edge, between the sides)."""
    p = PushChairConfig.load().perception
    q = np.r_[0.3, -0.2, 0.7, 0.5, np.zeros(18)]
    depth = 2 * p.front_to_root_m  # root in the middle of the seat
    face = seat_face(q, turn=turn, depth=depth)
    view = seat_estimate(face, q, p)
    assert view.seen and view.source == "seat"
    truth = to_world(q, np.array([0.62, 0.0]))
    assert np.linalg.norm(view.centre_xy - truth) < 0.025
    assert abs((view.front_yaw - (q[2] + turn) + np.pi) % (2 * np.pi) - np.pi) < 0.06
    assert view.tilt_rad < 0.02


def test_a_tipping_seat_reads_as_tilted():
    p = PushChairConfig.load().perception
    q = np.r_[0.0, 0.0, 0.0, 0.5, np.zeros(18)]
    face = seat_face(q, turn=0.0, depth=2 * p.front_to_root_m)
    face[:, 2] += np.tan(0.2) * (face[:, 0] - 0.62)  # leaning forward by 0.2 rad
    view = seat_estimate(face, q, p)
    assert view.seen and abs(view.tilt_rad - 0.2) < 0.03


def test_seat_far_ahead_is_a_glimpse_not_a_view():
    p = PushChairConfig.load().perception
    q = np.r_[0.0, 0.0, 0.0, 0.5, np.zeros(18)]
    assert not seat_estimate(seat_face(q, centre_ahead=1.2, cut_x=0.9), q, p).seen


def test_tracker_rejects_an_outlier_and_follows_the_robot_while_held():
    cfg = PushChairConfig.load().belief
    t = ChairTracker(cfg, still_steps=3)
    q = np.r_[0.0, 0.0, 0.0, 0.5, np.zeros(18)]
    seen = lambda xy: {"seat": ChairView(True, np.asarray(xy, float), 0.0, "seat")}  # noqa: E731
    t.update(seen([0.6, 0.0]), q)
    t.update(seen([1.5, 0.0]), q)  # one wild estimate
    assert np.allclose(t.centre, [0.6, 0.0])
    t.hold(q)
    q2 = q.copy()
    q2[0], q2[2] = 0.3, 0.5
    t.update({}, q2)  # nothing seen: the chair moved with the robot
    assert np.allclose(t.centre, to_world(q2, np.array([0.6, 0.0])))


def test_robot_frame_helpers():
    q = np.r_[0.4, -1.0, 2.0, 0.5, np.zeros(18)]
    p = np.array([[0.3, 0.2], [-1.0, 4.0]])
    assert np.allclose(to_world(q, to_robot(q, p)), p)
    assert np.allclose(to_robot(q, to_world(q, np.array([1.0, 0.0]))), [1.0, 0.0])
    assert np.allclose(velocity_target(q, [0.5, 0.0], 20.0) - q[:2], [0.025, 0.0])
    assert abs(yaw_target(q, q[2] + 2.0, 0.4, 2.0) - (q[2] + 0.2)) < 1e-9
    assert np.allclose(heading(0.0), [1, 0]) and speed_towards(10.0, 0.3, 1.0) == 0.3


@pytest.mark.parametrize("path", fixture_paths("PushChair", "test")[:3], ids=lambda p: p.name[:35])
def test_recorded_start_frames_give_a_chair_and_a_hug(policy, path):
    fx = load_fixture(path)
    policy.reset()
    frame = fx.frames[0]
    action = policy.act(frame.obs)
    assert policy.tracker.seen
    assert np.linalg.norm(policy.tracker.centre - frame.truth["chair_centre"][:2]) < 0.15
    assert np.all(np.abs(action) <= 1)
    assert policy.behavior_state.split(" > ")[-1] in ("GoBehind", "HugPosture")


@pytest.mark.sim
def test_chair_moves_towards_the_target_in_the_simulator():
    gym = pytest.importorskip("gymnasium")
    import az_manipulator  # noqa: F401  (registers the tasks)

    env = gym.make(ENV, split="test", camera_size=(200, 80))
    try:
        obs, info = env.reset(seed=3)  # a level where the target lies nearly straight beyond the chair
        start = float(info["dist_to_target"])
        p = PushChairPolicy(ENV)
        for _ in range(100):  # engaged by about step 40, then about 0.27 m per 20 steps
            obs, _, term, trunc, info = env.step(p.act(obs))
            if term or trunc:
                break
        assert float(info["dist_to_target"]) < start - 0.3, p.failure_reason
        assert float(info["tilt"]) < 0.05 * np.pi
    finally:
        env.close()
