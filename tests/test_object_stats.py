"""scripts/object_stats.py: where a door's hinge is, read from the simulator (the README's table)."""
import importlib.util
from pathlib import Path

import pytest

SPEC = importlib.util.spec_from_file_location("object_stats", Path(__file__).parents[1] / "scripts" / "object_stats.py")
object_stats = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(object_stats)


@pytest.mark.sim
@pytest.mark.parametrize("model_id", ["door-test-007", "door-test-001", "door-test-002"])
def test_hinge_side_matches_the_generator(model_id):
    """Bottom-hinged door-test-007, left-hinged 001, right-hinged 002: the link frame lies on the
    hinge line, so the side is judged from the door's mass centre."""
    gym = pytest.importorskip("gymnasium")
    import az_manipulator  # noqa: F401  (registers the tasks)
    from az_manipulator.sim.objects import splits

    spec = splits.generate(splits.get_model(model_id))
    env = gym.make("OpenCabinetDoor-v0", split="test", model_id=model_id, link_index=0, obs_mode="agent")
    try:
        env.reset(seed=0)
        u = env.unwrapped
        assert object_stats.hinge_side(env, u) == spec.meta["hinge_sides"][u.target_link_names[0]]
    finally:
        env.close()


class _FakeCabinetEnv:
    """Two models of three target links each; a reset's own draw always picks link 2."""

    def __init__(self):
        self.unwrapped = self
        self.models = [type("M", (), {"model_id": m}) for m in ("a", "b")]
        self.target_link_names = ["door_0", "door_1", "door_2"]
        self.fixed_link_index = None
        self.model_id, self.target_index = None, None

    def reset(self, seed=None, options=None):
        self.model_id = options["model_id"]
        self.target_index = 2 if self.fixed_link_index is None else self.fixed_link_index
        return {}, {}

    def close(self):
        pass


def test_every_target_link_is_measured_once(monkeypatch):
    import gymnasium

    monkeypatch.setattr(gymnasium, "make", lambda *a, **k: _FakeCabinetEnv())
    monkeypatch.setattr(object_stats, "measure_cabinet", lambda env, obs, task: {
        "model": env.model_id, "link": env.target_index})
    _, rows = object_stats.measure_source("door", "procedural:test", None, 10)
    assert [(r["model"], r["link"]) for r in rows] == [(m, k) for m in ("a", "b") for k in range(3)]
