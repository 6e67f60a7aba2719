"""Run a cabinet policy on a few test levels and print what happened in each episode.

    python scripts/run_cabinet_policy.py --env OpenCabinetDrawer-v0 --config default --levels 0-9
    python scripts/run_cabinet_policy.py --env OpenCabinetDoor-v0 --levels 3,7 --camera 200x80 --trace

For our own iteration only; the evaluator (az_manipulator/evaluation) gives the official numbers.
"""
from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import az_manipulator  # noqa: F401  (registers the tasks)
from az_manipulator.evaluation.levels import parse_levels
from az_manipulator.policies.open_cabinet import OpenCabinetDoorPolicy, OpenCabinetDrawerPolicy

POLICIES = {"OpenCabinetDrawer-v0": OpenCabinetDrawerPolicy, "OpenCabinetDoor-v0": OpenCabinetDoorPolicy}


def run_episode(env, policy, level: int, trace: bool) -> dict:
    obs, info = env.reset(seed=level)
    policy.reset()
    latencies, steps, state = [], 0, None
    terminated = truncated = False
    while not (terminated or truncated):
        t0 = time.perf_counter()
        action = policy.act(obs)
        latencies.append(time.perf_counter() - t0)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        if trace and policy.behavior_state != state:
            state = policy.behavior_state
            print(f"    step {steps:3d} open {info['open_fraction']:.2f} progress {policy.scene.progress}  {state}")
    ms = np.array(latencies) * 1000
    return dict(level=level, success=bool(info["success"]), steps=steps, open_fraction=float(info["open_fraction"]),
                model=info.get("model_id"), state=policy.behavior_state, failure=policy.failure_reason,
                p50=float(np.percentile(ms, 50)), p99=float(np.percentile(ms, 99)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="OpenCabinetDrawer-v0", choices=sorted(POLICIES))
    ap.add_argument("--config", default="default")
    ap.add_argument("--levels", default="0-4")
    ap.add_argument("--split", default="test")
    ap.add_argument("--camera", default=None, help="WxH, e.g. 200x80 for quick runs (targets: full 400x160)")
    ap.add_argument("--trace", action="store_true", help="print each change of the tree's active path")
    args = ap.parse_args()

    kwargs = {"split": args.split}
    if args.camera:
        w, h = (int(v) for v in args.camera.lower().split("x"))
        kwargs["camera_size"] = (w, h)
    env = gym.make(args.env, **kwargs)
    policy = POLICIES[args.env](args.env, config=args.config)
    results = []
    for level in parse_levels(args.levels):
        r = run_episode(env, policy, level, args.trace)
        results.append(r)
        print(f"level {level:3d} {r['model']}: success {r['success']} steps {r['steps']} "
              f"open {r['open_fraction']:.2f} act p50 {r['p50']:.1f} ms p99 {r['p99']:.1f} ms\n"
              f"    state: {r['state']}\n    failure: {r['failure']}", flush=True)
    env.close()
    rate = np.mean([r["success"] for r in results]) if results else float("nan")
    print(f"success_rate: {rate:.3f} ({sum(r['success'] for r in results)}/{len(results)}) env {args.env} "
          f"config {args.config} camera {args.camera or '400x160'}")


if __name__ == "__main__":
    main()
