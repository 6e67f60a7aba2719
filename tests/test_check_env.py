"""gymnasium's own conformance suite (``gymnasium.utils.env_checker.check_env``) on all four
tasks in both observation modes, every check on (render and close checks included).

It runs on the env users get from ``gym.make`` (numpy in and out), so gymnasium's note that the
env is wrapped is expected; so are its notes on the unbounded Box spaces (the agent vector and
the point coordinates have no bounds). Any other warning, e.g. "observations are not equal
although similar", fails the test: a level must replay exactly.
"""
import gc
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import az_manipulator  # noqa: F401  (registers the -v0 ids)

pytestmark = pytest.mark.sim

TASKS = ("OpenCabinetDrawer-v0", "OpenCabinetDoor-v0", "PushChair-v0", "MoveBucket-v0")
SMALL_CAMERAS = (16, 8)  # the check is about the API, not the picture
SMALL_RENDER_CAMERA = {"width": 64, "height": 48}  # the video camera (512 x 384), small likewise
EXPECTED_WARNINGS = ("is different from the unwrapped version",
                     "Box observation space minimum value is -infinity",
                     "Box observation space maximum value is infinity")


@pytest.fixture(autouse=True, scope="module")
def warm_simulator():
    """Two costs that have nothing to do with what is checked, paid once for the module:
    SAPIEN compiles its shaders (15 s on lavapipe) whenever a renderer starts after the last
    env that held one closed, so one env holds it meanwhile; and ManiSkill runs gc.collect()
    on every scene rebuild (about 15 per check_env), 0.3 s each unless the already-loaded
    libraries are frozen out of the collector's sight (then 3 ms)."""
    holder = gym.make("PushChair-v0", obs_mode="agent", render_mode="rgb_array",
                      human_render_camera_configs=SMALL_RENDER_CAMERA)
    holder.reset(seed=0)
    holder.render()
    gc.collect()
    gc.freeze()
    yield
    gc.unfreeze()
    holder.close()


@pytest.mark.parametrize("obs_mode", ["agent", "pointcloud"])
@pytest.mark.parametrize("task", TASKS)
def test_gymnasium_check_env_passes(task, obs_mode):
    kwargs = dict(obs_mode=obs_mode, human_render_camera_configs=SMALL_RENDER_CAMERA)
    if obs_mode == "pointcloud":
        kwargs["camera_size"] = SMALL_CAMERAS
    env = gym.make(task, **kwargs)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env)
    finally:
        env.close()
    notes = [str(w.message) for w in caught if "WARN:" in str(w.message)]  # gymnasium's logger.warn
    unexpected = [n for n in notes if not any(e in n for e in EXPECTED_WARNINGS)]
    assert not unexpected, unexpected


@pytest.mark.parametrize("task", ["OpenCabinetDoor-v0", "MoveBucket-v0"])
def test_unseeded_reset_draws_its_level_from_the_last_seed(task):
    env = gym.make(task, obs_mode="agent")
    try:
        levels = []
        for _ in range(2):
            _, info = env.reset(seed=123)
            assert info["level"] == 123
            levels.append([env.reset()[1]["level"] for _ in range(3)])
        assert levels[0] == levels[1]  # the same three levels after the same seed
        assert len(set(levels[0])) == 3 and 123 not in levels[0]
        env.reset(seed=456)
        assert env.reset()[1]["level"] != levels[0][0]
    finally:
        env.close()


def test_render_gives_a_numpy_frame():
    env = gym.make("PushChair-v0", obs_mode="agent", render_mode="rgb_array",
                   human_render_camera_configs=SMALL_RENDER_CAMERA)
    try:
        env.reset(seed=1)
        frame = env.render()
        assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
        assert frame.shape == (48, 64, 3) and frame.max() > 0
        assert "human" not in env.metadata["render_modes"]  # needs a display; not offered
    finally:
        env.close()


@pytest.mark.parametrize("task", TASKS)
def test_a_level_replays_exactly_after_an_episode(task):
    """reset(seed=s) after 40 random steps gives the same first step as a fresh env's reset(seed=s)."""
    fresh = gym.make(task, obs_mode="agent")
    fresh.action_space.seed(5)
    action = fresh.action_space.sample()
    try:
        fresh.reset(seed=77)
        want_obs, _, _, _, want_info = fresh.step(action)
    finally:
        fresh.close()
    env = gym.make(task, obs_mode="agent")
    try:
        env.action_space.seed(6)
        env.reset(seed=77)
        for _ in range(40):
            env.step(env.action_space.sample())
        env.reset(seed=77)
        obs, _, _, _, info = env.step(action)
    finally:
        env.close()
    assert np.array_equal(obs["agent"], want_obs["agent"])
    assert info == want_info
