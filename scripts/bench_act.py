"""Latency of a task policy's ``act()`` over whole episodes, on one core.

    python scripts/bench_act.py --env OpenCabinetDrawer-v0 --config default --levels 0-1 --core 0

Prints ``name: value unit`` lines (per stage and overall), the last line a summary. Targets, IK
included: cabinet tasks p50 <= 10 ms, p99 <= 60 ms; PushChair and MoveBucket (dual-arm IK)
p50 <= 15 ms, p99 <= 80 ms. The simulator's own step time is not counted. Cabinet tasks also
time the grasp sampler per call (``grasp.sampler`` of the config; it runs inside act() whenever
the merged handle is re-estimated): p99 <= 30 ms.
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
SAMPLER_P99_MS = 30.0  # the grasp sampler, per call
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
    sampler_s = time_grasp_sampler() if "Cabinet" in args.env else None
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
    sampler_note = ""
    if sampler_s is not None:
        g = np.array(sampler_s) * 1000
        g50, g99 = (np.percentile(g, 50), np.percentile(g, 99)) if len(g) else (np.nan, np.nan)
        print(f"grasp_sampler: {policy.cfg.grasp.sampler}")
        print(f"grasp_sampler_calls: {len(g)} count")
        print(f"grasp_sampler_p50: {g50:.2f} ms")
        print(f"grasp_sampler_p99: {g99:.2f} ms")
        print(f"grasp_sampler_max: {g.max() if len(g) else np.nan:.2f} ms")
        ok = ok and len(g) > 0 and g99 <= SAMPLER_P99_MS
        sampler_note = f", grasp sampler ({policy.cfg.grasp.sampler}) p99 {g99:.2f} ms (target <= {SAMPLER_P99_MS:g}) over {len(g)} calls"
    print(f"summary: {args.env} act p50 {p50:.2f} ms (target <= {target_p50:g}), p99 {p99:.2f} ms "
          f"(target <= {target_p99:g}) over {len(ms)} calls, {len(levels)} episodes{sampler_note}: "
          f"{'PASS' if ok else 'FAIL'}")


def time_grasp_sampler() -> list[float]:
    """Seconds of each grasp-candidate call the cabinet policies make (the episode calls
    ``perception.grasp_candidates`` through the module, so wrapping it there times every call)."""
    from az_manipulator.policies.cabinet import perception

    inner, seconds = perception.grasp_candidates, []

    def timed(*a, **kw):
        t0 = time.perf_counter()
        out = inner(*a, **kw)
        seconds.append(time.perf_counter() - t0)
        return out

    perception.grasp_candidates = timed
    return seconds


if __name__ == "__main__":
    main()
