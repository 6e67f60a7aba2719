"""``az-manipulator demo``: make a task, run one episode with random actions, say what happened."""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def main(argv=None) -> int:
    import az_manipulator

    p = argparse.ArgumentParser(prog="az-manipulator demo", description=__doc__)
    p.add_argument("--env", default="OpenCabinetDrawer-v0", help=f"one of {', '.join(az_manipulator.TASK_IDS)}")
    p.add_argument("--split", default="test", choices=("train", "test"))
    p.add_argument("--level", type=int, default=0)
    p.add_argument("--steps", type=int, default=50, help="at most this many steps (the task stops at 200)")
    args = p.parse_args(argv)
    if args.env not in az_manipulator.TASK_IDS:
        print(f"az-manipulator demo: unknown env {args.env!r}; choose from {', '.join(az_manipulator.TASK_IDS)}",
              file=sys.stderr)
        return 2
    import gymnasium as gym

    t0 = time.perf_counter()
    env = gym.make(args.env, split=args.split)
    obs, info = env.reset(seed=args.level)
    print(f"{args.env} split={args.split} level={args.level}: model {info['model_id']}, target {info['target_index']}, "
          f"{len(obs['pointcloud']['xyz'])} points, masks {obs['pointcloud']['seg'].sum(0).tolist()} "
          f"(made and reset in {time.perf_counter() - t0:.1f} s)")
    rng = np.random.default_rng(args.level)
    t1 = time.perf_counter()
    steps = 0
    for steps in range(1, args.steps + 1):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        if terminated or truncated:
            break
    dt = (time.perf_counter() - t1) / max(steps, 1)
    flags = {k: v for k, v in info.items() if isinstance(v, (bool, float)) and k not in ("reconfigure",)}
    print(f"random actions for {steps} steps ({dt * 1e3:.0f} ms/step): " +
          ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in flags.items()))
    env.close()
    return 0
