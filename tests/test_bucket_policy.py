"""The MoveBucket policy on synthetic and recorded observations (no simulator), plus one short
sim check."""
import numpy as np
import py_trees
import pytest

import obs_builders
from az_manipulator.obs_format import ObservationError
from az_manipulator.perception.fixtures import fixture_paths, load_fixture
from az_manipulator.policies.bucket.config import MoveBucketConfig
from az_manipulator.policies.bucket.perception import BucketView, bucket_view
from az_manipulator.policies.bucket.policy import MoveBucketPolicy
from az_manipulator.policies.bucket.tracking import BucketTracker

ENV = "MoveBucket-v0"
START_Q = np.r_[0.5, np.tile(np.r_[[0, 0, 0, -1.5, 0, 3, 0.78], 0.02, 0.02], 2)]  # height, both arms


def agent_vector(base=(-1.1, -0.96, 1.33), height=0.5) -> np.ndarray:
    q = START_Q.copy()
    q[0] = height
    return obs_builders.agent_vector("dual", base, q)


def cloud(points: np.ndarray) -> dict:
    xyz = np.asarray(points, np.float32).reshape(-1, 3)
    return {"xyz": xyz, "rgb": np.zeros_like(xyz), "seg": np.zeros((len(xyz), 1), bool)}


def ring(centre, inner, outer, z, step=0.004) -> np.ndarray:
    """A rim's top face: an annulus at height ``z``."""
    r, t = np.meshgrid(np.arange(inner, outer, step), np.arange(0, 2 * np.pi, step / outer))
    return np.column_stack([centre[0] + (r * np.cos(t)).ravel(), centre[1] + (r * np.sin(t)).ravel(),
                            np.full(r.size, z)])


def wall(centre, radius, z_lo, z_hi, step=0.006) -> np.ndarray:
    z, t = np.meshgrid(np.arange(z_lo, z_hi, step), np.arange(0, 2 * np.pi, step / radius))
    return np.column_stack([centre[0] + radius * np.cos(t).ravel(), centre[1] + radius * np.sin(t).ravel(), z.ravel()])


@pytest.fixture(scope="module")
def policy():
    return MoveBucketPolicy(ENV)


@pytest.mark.parametrize("variant", ["default", "paper"])
def test_trees_build_with_the_variants_branches(variant):
    p = MoveBucketPolicy(ENV, config=variant)
    names = {n.name for n in p.runner.root.iterate()}
    assert {"SeeBucket", "HugBody", "Carry", "SetDown", "LetGo", "BackOff", "HoldDelivered"} <= names
    assert {"PlanHug", "Squeeze", "LetGoAfterFailure"} <= names
    # decision.hold picks the branches when the tree is built: the rim grasp is the paper's only
    assert ({"GraspRim", "ThinRim", "PlanGrasp", "CloseOnRim", "HugIt"} <= names) == (variant == "paper")
    assert not ({"GraspRim", "PlanGrasp"} & names) or variant == "paper"
    assert "MoveBucket" in py_trees.display.ascii_tree(p.runner.root)


def test_a_bad_hold_choice_is_refused_naming_the_allowed_ones(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("base: default\ndecision:\n  hold: pinch\n")
    with pytest.raises(ValueError, match=r"decision\.hold: 'pinch' is not one of \['hug_all', 'grasp_thin_rims'\]"):
        MoveBucketConfig.load(str(bad))


def test_leaves_register_their_board_keys_and_share_one_episode_object():
    from az_manipulator.policies.bucket.episode import BucketEpisode
    from az_manipulator.policies.dual_arm import EPISODE_KEY

    p = MoveBucketPolicy(ENV, config="paper")
    assert isinstance(p.board.get(EPISODE_KEY), BucketEpisode) and p.board.get(EPISODE_KEY) is p.episode
    leaves = {n.name: n for n in p.runner.root.iterate() if not n.children}
    short = lambda keys: {k.split("/")[-1] for k in keys}  # noqa: E731
    plan = leaves["PlanGrasp"].keys
    assert {EPISODE_KEY, "ik_result", "command"} <= short(plan.write) and "q" in short(plan.read)
    assert short(leaves["ThinRim"].keys.write) == set(), "a condition writes nothing"
    assert short(leaves["ThinRim"].keys.read) == {"q", EPISODE_KEY}


def test_variants_differ_where_they_should():
    d, p = MoveBucketConfig.load("default"), MoveBucketConfig.load("paper")
    assert d.decision.hold == "hug_all" and p.decision.hold == "grasp_thin_rims"
    assert d.done.max_attempts > p.done.max_attempts == 1
    assert p.control.yaw_kp is None


@pytest.mark.parametrize("points", [np.zeros((0, 3)), np.full((400, 3), np.nan), np.full((40, 3), -np.inf)])
def test_empty_or_invalid_clouds_never_raise(policy, points):
    policy.reset()
    obs = {"agent": agent_vector(), "pointcloud": cloud(points)}
    for _ in range(3):
        action = policy.act(obs)
        assert action.shape == (22,) and np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1)
    assert "SeeBucket" in policy.behavior_state and policy.failure_reason


def test_rgbd_observation_raises_at_first_call():
    p = MoveBucketPolicy(ENV)
    with pytest.raises(ObservationError):
        p.act({"agent": agent_vector(), "image": {"rgb": np.zeros((160, 400, 3))}})


def test_rim_lip_and_handle_clutter_from_a_synthetic_bucket():
    """A thick lip (outer face 9 cm tall) and a wire lying over the rim on one side: the lip's
    underside is found on its outer face, and the wire's side is the cluttered one."""
    p = MoveBucketConfig.load().perception
    c, inner, outer, top = np.array([0.5, -0.2]), 0.10, 0.19, 0.28
    pts = np.concatenate([ring(c, inner, outer, top), wall(c, outer, top - 0.09, top),
                          wall(c, inner + 0.01, 0.13, top)])
    t = np.linspace(np.pi / 2, 3 * np.pi / 2, 80)  # wire over the -x half, just inside the rim, at rim height
    wire = np.column_stack([c[0] + 0.09 * np.cos(t), c[1] + 0.09 * np.sin(t), np.full(len(t), top + 0.005)])
    v = bucket_view(np.concatenate([pts, wire]), p)
    assert v.seen and not v.graspable
    assert np.linalg.norm(v.centre_xy - c) < 0.01 and abs(v.rim_z - top) < 0.005
    assert abs(v.lip_bottom_m - (top - 0.09)) < 0.01
    wire_side, free_side = np.cos(v.sector_angles) < -0.5, np.cos(v.sector_angles) > 0.5
    assert v.handle_clutter[wire_side].sum() > 30 and v.handle_clutter[free_side].sum() == 0


def test_a_grip_standing_over_a_thin_rim_is_no_rim_but_the_seeds_rule_takes_it():
    """A 1 cm rim and, 8 cm above it, a handle's grip: a dense bar across the middle that fills
    its slice better than the thin rim. The ring test keeps the rim; the seed's highest full
    slice (the paper variant) reads the grip."""
    c, top = np.array([0.5, -0.2]), 0.34
    body = np.concatenate([ring(c, 0.165, 0.175, top, step=0.004), wall(c, 0.175, 0.12, top)])
    gy, gz = np.meshgrid(np.arange(-0.06, 0.06, 0.002), np.arange(top + 0.07, top + 0.09, 0.002))
    grip = np.column_stack([np.full(gy.size, c[0]), c[1] + gy.ravel(), gz.ravel()])
    pts = np.concatenate([body, np.repeat(grip, 3, axis=0)])
    d, p = MoveBucketConfig.load("default").perception, MoveBucketConfig.load("paper").perception
    assert d.rim_min_sectors > 0 == p.rim_min_sectors
    assert abs(bucket_view(pts, d).rim_z - top) < 0.01
    assert bucket_view(pts, p).rim_z > top + 0.05


def test_tracker_follows_a_held_bucket_and_sees_a_slip():
    t = BucketTracker(smoothing=0.5, gate_m=0.1)
    q = np.r_[0.0, 0.0, 0.0, 0.3, np.zeros(18)]
    view = lambda xy, z: BucketView(True, np.asarray(xy, float), z, 0.15, 0.17, 0.02, True, z - 0.02)  # noqa: E731
    t.update(view([0.58, 0.0], 0.3), q)
    t.hold(q)
    q2 = q.copy()
    q2[0], q2[3] = 0.2, 0.5  # drove 0.2 m forward and lifted 0.2 m
    t.update(BucketView(False), q2)
    assert np.allclose(t.centre, [0.78, 0.0]) and abs(t.rim_z - 0.5) < 1e-9
    t.update(view([0.78, 0.0], 0.38), q2)  # the rim is seen 12 cm below the hands
    assert t.drop_m > 0.1


def test_tracker_on_the_hands_takes_sagging_arms_for_no_slip():
    """A heavy bucket: the actuator rises 6 cm while the arms bend and the hands stay put, so the
    rim stays where it was. Against the actuator that reads as a 6 cm slip; against the hands,
    none. A rim that drops below the hands is a slip either way."""
    view = lambda z: BucketView(True, np.array([0.58, 0.0]), z, 0.15, 0.17, 0.02, True, z - 0.02)  # noqa: E731
    q, lifted = np.r_[0.0, 0.0, 0.0, 0.3, np.zeros(18)], np.r_[0.0, 0.0, 0.0, 0.36, np.zeros(18)]
    on_actuator, on_hands = BucketTracker(0.5, 0.1), BucketTracker(0.5, 0.1)
    for t in (on_actuator, on_hands):
        t.update(view(0.45), q)
    on_actuator.hold(q)
    on_hands.hold(q, lift_z=0.40)
    on_actuator.update(view(0.45), lifted)
    on_hands.update(view(0.45), lifted, lift_z=0.40)
    assert on_actuator.drop_m == pytest.approx(0.06) and on_hands.drop_m == pytest.approx(0.0)
    on_hands.update(view(0.37), lifted, lift_z=0.40)
    assert on_hands.drop_m == pytest.approx(0.08)


def test_a_slip_needs_the_top_of_the_bucket_down_with_its_rim():
    """With the rim hidden by the arms, a lifted real bucket's foot ring read as its rim, 34 cm
    below the hands, while the top of its points stayed where it was: no slip with
    ``lift.slip_top_m``. A rim and top both down are one; a step with the rim unseen keeps the
    last estimate's verdict; letting go clears it."""
    def view(rim, top):
        return BucketView(True, np.array([0.58, 0.0]), rim, 0.15, 0.17, 0.02, True, rim - 0.02, top_z=top)

    q = np.r_[0.0, 0.0, 0.0, 0.3, np.zeros(18)]
    t = BucketTracker(0.5, 0.1)
    t.update(view(0.45, 0.55), q)  # the rim at 0.45, a handle standing 10 cm over it
    t.hold(q)
    assert not t.dropped_by(0.06) and not t.dropped_by(0.06, 0.03)
    t.update(view(0.11, 0.54), q)  # the foot ring, the top 1 cm off
    assert t.dropped_by(0.06) and not t.dropped_by(0.06, 0.03)
    t.update(view(0.45, 0.55), q)
    assert not t.dropped_by(0.06)
    t.update(view(0.37, 0.50), q)  # the whole bucket going down: rim 8 cm, top 5 cm
    t.update(BucketView(False), q)
    assert t.dropped_by(0.06, 0.03) and not t.dropped_by(0.06, 0.06) and not t.dropped_by(0.1, 0.03)
    t.let_go()
    assert not t.dropped_by(0.06)
    d, p = MoveBucketPolicy(ENV, "default").cfg.lift, MoveBucketPolicy(ENV, "paper").cfg.lift
    assert d.slip_top_m == 0.03 and p.slip_top_m is None  # paper: the rim alone, as before


def test_upright_needs_the_standing_rim_s_radius():
    """A real bucket lying on its side passed the ring test, its fitted rim's radius about half the
    standing one's (0.07 against 0.133 m), and was reported delivered: with ``done.upright_radius_tol``
    an estimate is upright only with a radius near the first upright one's."""
    def view(inner, outer, ring=True):
        return BucketView(True, np.array([0.58, 0.0]), 0.3, inner, outer, outer - inner, True, 0.28, upright=ring)

    q = np.r_[0.0, 0.0, 0.0, 0.3, np.zeros(18)]
    strict, ring_only = BucketTracker(0.5, 0.1, upright_radius_tol=0.25), BucketTracker(0.5, 0.1)
    for t in (strict, ring_only):
        t.update(view(0.05, 0.10, ring=False), q)  # not a ring: sets no standing radius
        t.update(view(0.128, 0.138), q)
        t.update(view(0.12, 0.14), q)  # the same rim, seen a little differently
    assert strict.standing_radius_m == pytest.approx(0.133) and strict.upright_history == [False, True, True]
    for t in (strict, ring_only):
        t.update(view(0.045, 0.10), q)  # on its side: a ring to the test, half as wide
    assert strict.upright_history[-1] is False and ring_only.upright_history[-1] is True
    assert not strict.upright_seen(1) and strict.upright_seen(2)
    d, p = MoveBucketConfig.load("default").done, MoveBucketConfig.load("paper").done
    assert d.upright_radius_tol == 0.25 and p.upright_radius_tol is None


def test_a_bucket_view_s_top_is_a_high_percentile_of_its_points():
    rng = np.random.default_rng(0)
    ang = rng.uniform(-np.pi, np.pi, 4000)
    z = rng.uniform(0.1, 0.45, 4000)
    wall = np.column_stack([0.58 + 0.16 * np.cos(ang), 0.16 * np.sin(ang), z])
    stray = np.array([[0.58, 0.0, 0.9]])  # one stray far above does not move the top
    v = bucket_view(np.vstack([wall, stray]), MoveBucketConfig.load("default").perception)
    assert v.seen and 0.43 <= v.top_z <= 0.45


def test_the_hands_reference_comes_from_the_tcps_and_paper_keeps_the_actuator():
    q = np.r_[-1.1, -0.96, 1.33, 0.5, np.tile(np.r_[[0, 0, 0, -1.5, 0, 3, 0.78], 0.02, 0.02], 2)]
    d, p = MoveBucketPolicy(ENV, "default"), MoveBucketPolicy(ENV, "paper")
    hands = np.mean([T[2, 3] for T in d.kinematics.forward(q).values()])
    assert d.lift_reference_z(q) == pytest.approx(hands) and p.lift_reference_z(q) is None
    raised = q.copy()
    raised[3] += 0.1
    assert d.lift_reference_z(raised) == pytest.approx(hands + 0.1)


def test_majority_vote_on_the_rim_decides_the_branch():
    t = BucketTracker(0.5, 0.1)
    q = np.r_[0.0, 0.0, 0.0, 0.3, np.zeros(18)]
    for graspable in (True, False, True):
        t.update(BucketView(True, np.array([0.6, 0.0]), 0.3, 0.15, 0.17, 0.02, graspable), q)
    assert t.graspable()


@pytest.mark.parametrize("path", fixture_paths("MoveBucket", "test")[:4], ids=lambda p: p.name[:36])
def test_recorded_start_frames_give_the_rim_and_a_hug_plan(policy, path):
    fx = load_fixture(path)
    policy.reset()
    frame = fx.frames[0]
    action = policy.act(frame.obs)
    assert policy.tracker.seen
    assert np.linalg.norm(policy.tracker.centre - frame.truth["rim_centre"][:2]) < 0.02
    assert abs(policy.tracker.rim_z - float(frame.truth["rim_height"])) < 0.01
    assert policy.tracker.graspable() == bool(frame.truth["graspable"])
    assert "ReachPreHug" in policy.behavior_state, policy.failure_reason  # planned, on its way
    assert np.all(np.abs(action) <= 1)


@pytest.mark.sim
def test_bucket_is_lifted_in_the_simulator():
    gym = pytest.importorskip("gymnasium")
    import az_manipulator  # noqa: F401  (registers the tasks)

    env = gym.make(ENV, split="test", camera_size=(200, 80))
    try:
        obs, info = env.reset(seed=0)
        u = env.unwrapped
        start_z = float(u.bucket_pose().p[2])
        p = MoveBucketPolicy(ENV)
        lifted = False
        for _ in range(60):
            obs, _, term, trunc, info = env.step(p.act(obs))
            lifted = lifted or float(u.bucket_pose().p[2]) > start_z + 0.12
            if lifted or term or trunc:
                break
        assert lifted, p.failure_reason
        assert bool(info["ball_in_bucket"])
    finally:
        env.close()


def lying_bucket(bottom_x, y, radius, length, floor_z, step=0.006) -> np.ndarray:
    """A bucket on its side: its wall a cylinder along +x from ``bottom_x`` resting on ``floor_z``,
    and its closed bottom a disc; the camera sees it all (the hardest case for the test)."""
    x, t = np.meshgrid(np.arange(bottom_x, bottom_x + length, step), np.arange(0, 2 * np.pi, step / radius))
    wall_pts = np.column_stack([x.ravel(), y + radius * np.cos(t).ravel(), floor_z + radius + radius * np.sin(t).ravel()])
    r, t = np.meshgrid(np.arange(0, radius, step), np.arange(0, 2 * np.pi, step / radius))
    disc = np.column_stack([np.full(r.size, bottom_x), y + (r * np.cos(t)).ravel(), floor_z + radius + (r * np.sin(t)).ravel()])
    return np.concatenate([wall_pts, disc])


def test_a_bucket_on_its_side_at_the_standing_rims_height_is_not_upright():
    """Lying on the platform (top 0.1 m), a 0.32 m wide bucket's top is at 0.42 m, within the
    on-platform tolerance of its standing rim (0.30 m tall: 0.40 m): no ring, so not delivered;
    the same bucket standing is a ring."""
    p = MoveBucketConfig.load("default").perception
    lying = bucket_view(lying_bucket(-0.15, 0.0, 0.16, 0.30, 0.1), p)
    assert lying.seen and not lying.upright
    c = np.array([0.0, 0.0])
    standing = bucket_view(np.concatenate([ring(c, 0.15, 0.16, 0.40), wall(c, 0.16, 0.1, 0.40)]), p)
    assert standing.seen and standing.upright and abs(standing.rim_z - 0.40) < 0.01


def test_delivered_needs_the_bucket_upright_in_the_latest_views():
    tracker = BucketTracker(0.5, 0.1)
    seen = dict(centre_xy=np.zeros(2), rim_z=0.4)
    for upright in (True, False, False):
        tracker.update(BucketView(True, upright=upright, **seen), np.zeros(4))
    assert tracker.upright_seen(3) and not tracker.upright_seen(2)


def test_upright_check_without_the_ring_test_is_refused(tmp_path):
    cfg = tmp_path / "no_ring.yaml"
    cfg.write_text("base: default\nperception:\n  rim_min_sectors: 0\n")
    with pytest.raises(ValueError, match="upright_views"):
        MoveBucketConfig.load(str(cfg))


@pytest.mark.parametrize("variant", ["default", "paper"])
def test_a_hug_lets_go_with_each_hand_straight_out_from_the_wall(variant):
    """Releasing a hug, the hands go straight out from the bucket's wall by the squeeze and a
    margin, height and orientation kept (to the pre-hug joints, a real bucket's right hand swept
    the wall and dragged it); the paper variant keeps the pre-hug joints."""
    from az_manipulator.policies.bucket.episode import HoldPlan
    from az_manipulator.robot_geometry import BOTH_ARMS
    p = MoveBucketPolicy(ENV, config=variant)
    p.reset()
    q = np.r_[-1.1, -0.96, 1.33, 0.5, np.tile(np.r_[[0, 0.3, 0, -1.8, 0, 2.4, 0.78], 0.02, 0.02], 2)]
    tcp = {s: p.kinematics.tcp_pose(q, s) for s in ("right", "left")}
    centre = (tcp["right"][:2, 3] + tcp["left"][:2, 3]) / 2
    p.board.set("q", q)
    p.episode.tracker.view = BucketView(True, centre_xy=centre, rim_z=0.4, outer_radius_m=0.15)
    pre_hug = q[BOTH_ARMS] + 0.2
    p.episode.plan = HoldPlan("hug", q.copy(), q.copy(), "close", pre_hug.copy())
    let_go = next(n for n in p.runner.root.iterate() if n.name == "LetGo")
    let_go.start()
    goal = let_go.goal
    if variant == "paper":
        assert np.allclose(goal[BOTH_ARMS], pre_hug) and let_go.note is None
        return
    assert let_go.note is None
    out_m = p.cfg.hug.squeeze_m + p.cfg.release.retreat_clear_m
    for s in ("right", "left"):
        X = p.kinematics.tcp_pose(goal, s)
        was = np.linalg.norm(tcp[s][:2, 3] - centre)
        assert np.linalg.norm(X[:2, 3] - centre) == pytest.approx(was + out_m, abs=0.012)
        assert X[2, 3] == pytest.approx(tcp[s][2, 3], abs=0.012)
    assert not np.allclose(goal[BOTH_ARMS], pre_hug)
    p.episode.tracker.view = None  # the bucket not seen: the pre-hug joints, and the feedback says why
    let_go.start()
    assert np.allclose(let_go.goal[BOTH_ARMS], pre_hug) and "bucket not seen" in let_go.note
