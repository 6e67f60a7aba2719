"""Benchmark the rebuilt tasks: reset time, point-cloud step time at full camera resolution,
state-only step time. Prints `name: value unit` lines; the last line is a one-line summary.

    python scripts/bench_env.py [--env OpenCabinetDrawer-v0 ...] [--steps 40]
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

import az_manipulator  # noqa: E402,F401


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


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", nargs="+", default=["OpenCabinetDrawer-v0", "OpenCabinetDoor-v0"])
    p.add_argument("--steps", type=int, default=40)
    p.add_argument("--levels", type=int, default=3)
    args = p.parse_args()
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
