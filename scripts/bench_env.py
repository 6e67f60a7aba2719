"""Benchmark the rebuilt tasks: reset time, point-cloud step time at full camera resolution,
state-only step time. Prints `name: value unit` lines; the last line is a one-line summary.

    python scripts/bench_env.py [--env OpenCabinetDrawer-v0 ...] [--steps 40]
    python scripts/bench_env.py --compare-robot-visual [--env ...] [--steps 40]

``--compare-robot-visual`` times the point-cloud step with the full and the light robot
meshes side by side: both envs at the same level, their steps interleaved so that load from
other processes hits both alike. The last line is ``speedup: X.XXx``, the smallest per-task
ratio of the full-mesh step over the light-mesh step.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("LP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import az_manipulator  # noqa: E402
from az_manipulator.evaluation.envs import ROBOT_VISUALS  # noqa: E402


def bench(env_id: str, steps: int, levels: int) -> dict[str, float]:
    out = {}
    env = gym.make(env_id, split="test")
    n = env.action_space.shape[0]
    resets, step_times = [], []
    for level in range(levels):
        t = time.perf_counter()
        env.reset(seed=level)
        resets.append(time.perf_counter() - t)
        for _ in range(steps):
            t = time.perf_counter()
            env.step(np.zeros(n, np.float32))
            step_times.append(time.perf_counter() - t)
    env.close()
    out["reset_median"] = statistics.median(resets)
    out["pointcloud_step_median"] = statistics.median(step_times)
    env = gym.make(env_id, split="test", obs_mode="agent")
    env.reset(seed=0)
    t = time.perf_counter()
    for _ in range(steps * 5):
        env.step(np.zeros(n, np.float32))
    out["state_step_mean"] = (time.perf_counter() - t) / (steps * 5)
    env.close()
    return out


def compare_robot_visual(env_id: str, steps: int, levels: int) -> dict[str, float]:
    """Median point-cloud step (s) with each robot visual, interleaved step by step."""
    envs = {vis: gym.make(env_id, split="test", robot_visual=vis) for vis in ROBOT_VISUALS}
    n = envs["full"].action_space.shape[0]
    times: dict[str, list[float]] = {vis: [] for vis in envs}
    for level in range(levels):
        for env in envs.values():
            env.reset(seed=level)
        for _ in range(steps):
            for vis, env in envs.items():
                t = time.perf_counter()
                env.step(np.zeros(n, np.float32))
                times[vis].append(time.perf_counter() - t)
    for env in envs.values():
        env.close()
    return {vis: statistics.median(ts) for vis, ts in times.items()}


def main_compare(args) -> None:
    ratios = []
    for env_id in args.env:
        r = compare_robot_visual(env_id, args.steps, args.levels)
        ratio = r["full"] / r["light"]
        ratios.append(ratio)
        print(f"{env_id}.pointcloud_step_median_full: {r['full'] * 1e3:.1f} ms")
        print(f"{env_id}.pointcloud_step_median_light: {r['light'] * 1e3:.1f} ms")
        print(f"{env_id}.speedup: {ratio:.2f} x")
    print(f"speedup: {min(ratios):.2f}x")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", nargs="+", default=None,
                   help="env ids (default: the two cabinet tasks; all four with --compare-robot-visual)")
    p.add_argument("--steps", type=int, default=40, help="zero-action steps per level")
    p.add_argument("--levels", type=int, default=3, help="test levels 0..N-1")
    p.add_argument("--compare-robot-visual", action="store_true",
                   help="point-cloud step with full vs light robot meshes, side by side")
    args = p.parse_args()
    if args.compare_robot_visual:
        args.env = args.env or list(az_manipulator.TASK_IDS)
        return main_compare(args)
    args.env = args.env or ["OpenCabinetDrawer-v0", "OpenCabinetDoor-v0"]
    summary = []
    for env_id in args.env:
        r = bench(env_id, args.steps, args.levels)
        print(f"{env_id}.reset_median: {r['reset_median'] * 1e3:.0f} ms")
        print(f"{env_id}.pointcloud_step_median: {r['pointcloud_step_median'] * 1e3:.0f} ms")
        print(f"{env_id}.state_step_mean: {r['state_step_mean'] * 1e3:.1f} ms")
        summary.append(f"{env_id} reset {r['reset_median'] * 1e3:.0f} ms, pc step {r['pointcloud_step_median'] * 1e3:.0f} ms, "
                       f"state step {r['state_step_mean'] * 1e3:.1f} ms")
    print("summary: " + "; ".join(summary))


if __name__ == "__main__":
    main()
