"""Evaluator throughput: episodes per minute with 1 and 2 process-backend workers.

Fixed work: levels 0-3 of OpenCabinetDrawer-v0 (train), full 400x160 cameras, the zero-action
baseline (nothing opens, so every episode runs its 200 steps). Times are end to end, worker
start-up and env creation included, as a user would see them; "steady" rates leave the
start-up out (first episode start to last episode end). Prints ``name: value unit``
lines; the last line sums up. The CPU may be shared: the load average is printed for context.

    python scripts/bench_eval.py [--levels 0-3] [--workers 1,2]
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from az_manipulator.evaluation.levels import parse_levels
from az_manipulator.evaluation.runner import EvalOptions, run_evaluation

ENV = "OpenCabinetDrawer-v0"
POLICY = "az_manipulator.policies.baselines:ZeroPolicy"


def measure(levels: list[int], workers: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench_eval_") as out:
        start = time.perf_counter()
        outcome = run_evaluation(EvalOptions(envs=[ENV], split="train", levels=levels, out_dir=Path(out),
                                             policy=POLICY, workers=workers, progress=False))
        wall = time.perf_counter() - start
    errors = [r["error"]["reason"] for r in outcome.records if r["error"]]
    if errors or outcome.ran != len(levels):
        sys.exit(f"bench failed with {workers} worker(s): ran {outcome.ran}/{len(levels)}, errors {errors}")
    # Steady state: from the first episode's start to the last one's end (no start-up).
    span = max(r["finished_at"] for r in outcome.records) - min(r["started_at"] for r in outcome.records)
    return {"wall_s": wall, "rate": len(levels) / wall * 60.0, "steady_rate": len(levels) / span * 60.0,
            "episode_s": statistics.mean(r["wall_time_s"] for r in outcome.records),
            "steps": statistics.mean(r["steps"] for r in outcome.records)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="0-3")
    ap.add_argument("--workers", default="1,2", help="worker counts to compare, the first is the base")
    args = ap.parse_args()
    levels = parse_levels(args.levels)
    counts = [int(w) for w in args.workers.split(",")]
    print(f"cpu_count: {os.cpu_count()} cores")
    print(f"load_average_before: {os.getloadavg()[0]:.2f} runnable")
    print(f"episodes_per_run: {len(levels)} episodes")
    results = {}
    for n in counts:
        r = results[n] = measure(levels, n)
        print(f"wall_time_{n}_workers: {r['wall_s']:.1f} s")
        print(f"rate_{n}_workers: {r['rate']:.2f} episodes/min")
        print(f"steady_rate_{n}_workers: {r['steady_rate']:.2f} episodes/min")
        print(f"episode_time_{n}_workers: {r['episode_s']:.1f} s")
        print(f"steps_per_episode_{n}_workers: {r['steps']:.0f} steps")
    base = counts[0]
    speedups = {n: results[n]["rate"] / results[base]["rate"] for n in counts[1:]}
    steady = {n: results[n]["steady_rate"] / results[base]["steady_rate"] for n in counts[1:]}
    for n in speedups:
        print(f"speedup_{n}_workers: {speedups[n]:.2f} x")
        print(f"steady_speedup_{n}_workers: {steady[n]:.2f} x")
    print(f"load_average_after: {os.getloadavg()[0]:.2f} runnable")
    rates = ", ".join(f"{n} worker(s) {results[n]['rate']:.2f}/min" for n in counts)
    ups = ", ".join(f"{speedups[n]:.2f}x with {n} ({steady[n]:.2f}x steady state)" for n in speedups)
    print(f"summary: {ENV} zero-action, {len(levels)} episodes at 400x160: {rates}; speed-up {ups}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
