"""Run the privileged cabinet oracle over levels of a task and report its success rate.

    python scripts/run_oracle.py --env OpenCabinetDrawer-v0 --split test --levels 0-49

One line per episode, then `name: value unit` lines (success rate, its 95 % Wilson interval,
step and time statistics). The oracle reads simulator state: it shows that a task is solvable,
it is not a policy.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("LP_NUM_THREADS", "1")

from az_manipulator.evaluation.levels import parse_levels  # noqa: E402
from az_manipulator.sim.oracles import CabinetOracle  # noqa: E402
from az_manipulator.evaluation.metrics import wilson_interval  # noqa: E402
from az_manipulator.sim.oracles.episodes import contact_filter_problem, make_env, run_episode  # noqa: E402


def episode_line(r) -> str:
    verdict = "success" if r.success else "FAIL"
    line = (f"level {r.level:4d} {r.model_id}/{r.target_link} grasp={r.grasp_style} {verdict} steps={r.steps} "
            f"open={r.open_fraction:.2f} state={r.behavior_state} retries={len(r.events)} {r.wall_s:.1f}s")
    if r.failure_reason:
        line += f" | last failure: {r.failure_reason}"
    return line


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="OpenCabinetDrawer-v0", choices=["OpenCabinetDrawer-v0", "OpenCabinetDoor-v0"])
    p.add_argument("--split", default="test", choices=["train", "test"])
    p.add_argument("--levels", default="0-49")
    p.add_argument("--config", default=None, help="oracle config name or path (default configs/oracle_cabinet.yaml)")
    args = p.parse_args(argv)

    env = make_env(args.env, args.split)
    oracle = CabinetOracle(args.env, config=args.config)
    levels = parse_levels(args.levels)
    env.reset(seed=levels[0])
    problem = contact_filter_problem(env.unwrapped)
    if problem:
        print(f"WARNING: {problem}")
    start = time.perf_counter()
    results = []
    for level in levels:
        r = run_episode(env, oracle, level)
        results.append(r)
        print(episode_line(r), flush=True)
    env.close()

    wins = sum(r.success for r in results)
    lo, hi = wilson_interval(wins, len(results))
    won = [r.steps for r in results if r.success]
    print(f"env: {args.env}")
    print(f"split: {args.split}")
    print(f"episodes: {len(results)}")
    print(f"successes: {wins}")
    print(f"success_rate: {wins / len(results):.3f}")
    print(f"success_ci95_low: {lo:.3f}")
    print(f"success_ci95_high: {hi:.3f}")
    print(f"steps_to_success_median: {statistics.median(won) if won else float('nan'):.0f} steps")
    print(f"steps_to_success_max: {max(won) if won else float('nan'):.0f} steps")
    print(f"episodes_with_retries: {sum(bool(r.events) for r in results)}")
    act_ms = [t for r in results for t in r.act_ms]
    print(f"act_latency_median: {statistics.median(act_ms):.1f} ms")
    print(f"act_latency_p99: {sorted(act_ms)[int(0.99 * (len(act_ms) - 1))]:.1f} ms")
    print(f"wall_time: {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
