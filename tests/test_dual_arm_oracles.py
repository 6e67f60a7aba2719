"""The privileged PushChair / MoveBucket oracles: the task policies' own trees fed simulator truth
(chair pose; a perfect cloud of the bucket's surfaces). They act only through the action."""
import inspect

import numpy as np
import pytest

from az_manipulator.sim.oracles import bucket as oracle_bucket
from az_manipulator.sim.oracles import chair as oracle_chair
from az_manipulator.sim.oracles import surface
from az_manipulator.sim.oracles.chair import oracle_config
from task_checks import play_episode


def test_box_and_cylinder_samples_lie_on_their_surfaces():
    rng = np.random.default_rng(0)
    half = np.array([0.3, 0.1, 0.05])
    pts = surface._box(half, 500, rng)
    on_face = np.isclose(np.abs(pts), half).any(axis=1)
    assert on_face.all() and (np.abs(pts) <= half + 1e-12).all()
    cyl = surface._cylinder(0.2, 0.5, 500, rng)  # along local x
    r = np.linalg.norm(cyl[:, 1:], axis=1)
    on_side = np.isclose(r, 0.2)
    on_cap = np.isclose(np.abs(cyl[:, 0]), 0.5) & (r <= 0.2 + 1e-12)
    assert (on_side | on_cap).all() and on_side.any() and on_cap.any()


def test_oracle_config_applies_its_overrides_and_rejects_unknown_sections(tmp_path, monkeypatch):
    cfg = oracle_config()
    assert cfg.carry.max_tilt_rad == pytest.approx(0.14) and cfg.carry.speed_m_s == pytest.approx(0.35)
    from az_manipulator.policies.chair.config import PushChairConfig
    assert cfg.approach == PushChairConfig.load("default").approach  # untouched sections stay the policy's
    bad = tmp_path / "bad.yaml"
    bad.write_text("base_variant: default\noverrides:\n  flying:\n    speed_m_s: 1.0\n")
    with pytest.raises(ValueError, match="flying"):
        oracle_config(str(bad))


def test_dual_arm_oracles_act_only_through_the_action():
    forbidden = ("set_qpos", "set_qvel", "set_pose", "set_root_pose", "set_drive", "set_friction", ".step(")
    for module in (oracle_chair, oracle_bucket, surface):
        src = inspect.getsource(module)
        for word in forbidden:
            assert word not in src, f"{module.__name__} uses {word!r}"


def _play(env_id: str, oracle, level: int) -> dict:
    import gymnasium as gym

    import az_manipulator  # noqa: F401  (registers the tasks)

    env = gym.make(env_id, split="test", obs_mode="agent")
    try:
        return play_episode(env, oracle, seed=level, bind=True)
    finally:
        env.close()


@pytest.mark.sim
@pytest.mark.parametrize("level", [3, 6])
def test_chair_oracle_places_test_chairs(level):
    info = _play("PushChair-v0", oracle_chair.ChairOracle(), level)
    assert info["success"], float(info["dist_to_target"])


@pytest.mark.sim
@pytest.mark.parametrize("level", [0, 1])
def test_bucket_oracle_delivers_test_buckets(level):
    info = _play("MoveBucket-v0", oracle_bucket.BucketOracle(), level)
    assert info["success"]


def test_oracle_needs_the_env_before_acting():
    o = oracle_chair.ChairOracle()
    with pytest.raises(RuntimeError, match="bind_env"):
        o.perceive({}, np.zeros(22))
