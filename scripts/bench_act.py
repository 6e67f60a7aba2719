"""Latency of a task policy's ``act()`` over whole episodes, on one core.

    python scripts/bench_act.py --env OpenCabinetDrawer-v0 --config default --levels 0-1 --core 0

Prints ``name: value unit`` lines (per stage and overall), the last line a summary. Targets, IK
included: cabinet tasks p50 <= 10 ms, p99 <= 60 ms; PushChair and MoveBucket (dual-arm IK)
p50 <= 15 ms, p99 <= 80 ms. The simulator's own step time is not counted.
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "LP_NUM_THREADS"):
    os.environ[_var] = "1"  # before numpy loads: one core, as the evaluator's workers get

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from az_manipulator.evaluation.levels import parse_levels  # noqa: E402
from user_solution import TASK_POLICIES, UserPolicy  # noqa: E402

# (p50, p99) targets in ms, per task: the cabinet issue's and the chair/bucket issue's.
TARGETS_MS = {"OpenCabinetDrawer-v0": (10.0, 60.0), "OpenCabinetDoor-v0": (10.0, 60.0),
              "PushChair-v0": (15.0, 80.0), "MoveBucket-v0": (15.0, 80.0)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="OpenCabinetDrawer-v0", choices=sorted(TASK_POLICIES))
    ap.add_argument("--config", default="default")
    ap.add_argument("--levels", default="0-1")
    ap.add_argument("--camera", default=None, help="WxH (default: the task's 400x160)")
    ap.add_argument("--core", type=int, default=None, help="pin the process to this CPU core")
    args = ap.parse_args()
    if args.core is not None:
        os.sched_setaffinity(0, {args.core})

    import gymnasium as gym

    import az_manipulator  # noqa: F401  (registers the tasks)

    kwargs = {"split": "test"}
    if args.camera:
        kwargs["camera_size"] = tuple(int(v) for v in args.camera.lower().split("x"))
    env = gym.make(args.env, **kwargs)
    policy = UserPolicy(args.env, config=args.config)._impl  # the task policy itself: it keeps stage timings
    target_p50, target_p99 = TARGETS_MS[args.env]
    latencies, successes, levels = [], 0, parse_levels(args.levels)
    stage_totals = {}
    for level in levels:
        obs, info = env.reset(seed=level)
        policy.reset()
        policy.timings.clear()
        done = False
        while not done:
            t0 = time.perf_counter()
            action = policy.act(obs)
            latencies.append(time.perf_counter() - t0)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        successes += bool(info["success"])
        for stage, values in policy.timings.items():
            stage_totals.setdefault(stage, []).extend(values)
    env.close()
    ms = np.array(latencies) * 1000
    p50, p99 = np.percentile(ms, 50), np.percentile(ms, 99)
    print(f"env: {args.env}")
    print(f"config: {args.config}")
    print(f"camera: {args.camera or '400x160'}")
    print(f"episodes: {len(levels)} count")
    print(f"successes: {successes} count")
    print(f"act_calls: {len(ms)} count")
    for stage, values in stage_totals.items():
        s = np.array(values) * 1000
        print(f"{stage}_p50: {np.percentile(s, 50):.2f} ms")
        print(f"{stage}_p99: {np.percentile(s, 99):.2f} ms")
    print(f"act_mean: {ms.mean():.2f} ms")
    print(f"act_max: {ms.max():.2f} ms")
    print(f"act_p50: {p50:.2f} ms")
    print(f"act_p99: {p99:.2f} ms")
    ok = p50 <= target_p50 and p99 <= target_p99
    print(f"summary: {args.env} act p50 {p50:.2f} ms (target <= {target_p50:g}), p99 {p99:.2f} ms "
          f"(target <= {target_p99:g}) over {len(ms)} calls, {len(levels)} episodes: {'PASS' if ok else 'FAIL'}")


if __name__ == "__main__":
    main()
