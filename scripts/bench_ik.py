"""IK solve time on one core: median and p90 over reachable targets, single and dual arm.

    OMP_NUM_THREADS=1 python scripts/bench_ik.py [--n 200] [--seed 0]

Targets are FK poses of random valid configurations near the start pose; every solve starts
from the start pose with the base and height free. Prints ``name: value unit`` lines.
"""
from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # before numpy/drake load their thread pools

import argparse  # noqa: E402

import time  # noqa: E402

import numpy as np  # noqa: E402

from az_manipulator.planning.ik import RobotKinematics  # noqa: E402
from az_manipulator.planning.target_sampling import sample_targets  # noqa: E402

GOAL_MEDIAN_MS = {"single": 3.0, "dual": 10.0}


def bench(arms: str, n: int, seed: int) -> dict:
    kin = RobotKinematics(arms)
    q0 = kin.model.start_configuration(height=0.5)
    targets = sample_targets(kin, q0, n, np.random.default_rng(seed))
    kin.solve_ik(q0, targets[0])  # first call pays one-off set-up; not what a policy step sees
    results, cpu_ms = [], []
    for t in targets:
        c0 = time.thread_time()  # CPU time too: the wall clock suffers when the machine is shared
        results.append(kin.solve_ik(q0, t))
        cpu_ms.append((time.thread_time() - c0) * 1e3)
    times_ms = np.array([r.solve_time_s for r in results]) * 1e3
    return {"n": n, "success": float(np.mean([r.success for r in results])),
            "median_ms": float(np.median(times_ms)), "p90_ms": float(np.percentile(times_ms, 90)),
            "cpu_median_ms": float(np.median(cpu_ms)), "cpu_p90_ms": float(np.percentile(cpu_ms, 90)),
            "solver": kin.solver_name}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    summary = []
    for arms in ("single", "dual"):
        r = bench(arms, args.n, args.seed)
        print(f"{arms}_arm_targets: {r['n']} count")
        print(f"{arms}_arm_success_rate: {100 * r['success']:.1f} %")
        print(f"{arms}_arm_median_solve_time: {r['median_ms']:.2f} ms")
        print(f"{arms}_arm_p90_solve_time: {r['p90_ms']:.2f} ms")
        print(f"{arms}_arm_median_cpu_time: {r['cpu_median_ms']:.2f} ms")
        print(f"{arms}_arm_p90_cpu_time: {r['cpu_p90_ms']:.2f} ms")
        met = "met" if r["median_ms"] <= GOAL_MEDIAN_MS[arms] else "NOT met"
        summary.append(f"{arms} ({r['solver']}) median {r['median_ms']:.2f} ms p90 {r['p90_ms']:.2f} ms "
                       f"success {100 * r['success']:.1f}% (goal <= {GOAL_MEDIAN_MS[arms]:g} ms {met})")
    print("summary: " + " | ".join(summary) + f" [OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}]")


if __name__ == "__main__":
    main()
