"""Checks the simulator tests of every task share (test_cabinet_tasks, test_push_chair, test_move_bucket)."""
import numpy as np


def play_episode(env, actor, seed: int = 0, bind: bool = False) -> dict:
    """One episode of ``actor`` (a policy, or with ``bind`` an oracle bound to the env) from
    level ``seed``; the last step's info."""
    obs, info = env.reset(seed=seed)
    if bind:
        actor.bind_env(env.unwrapped)
    actor.reset()
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(actor.act(obs))
        done = terminated or truncated
    return info


def assert_random_actions_never_succeed(env, seed: int, levels: int) -> None:
    """Uniform random actions over whole episodes of the first ``levels`` levels: never a success."""
    rng = np.random.default_rng(seed)
    size = env.action_space.shape[0]
    for level in range(levels):
        env.reset(seed=level)
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(rng.uniform(-1, 1, size).astype(np.float32))
            assert not info["success"], f"random actions succeeded on level {level}"
            done = terminated or truncated


def assert_levels_draw_split_models(env, split_ids: set, levels: int = 60, min_distinct: int = 6) -> None:
    """The first ``levels`` level plans pick only models of the split, and at least ``min_distinct`` of them."""
    seen = {env.unwrapped._plan_level(level).entry.model_id for level in range(levels)}
    assert seen <= split_ids, seen - split_ids
    assert len(seen) >= min_distinct, seen
