"""Run a task policy on a few levels and print what happened in each episode.

    python scripts/run_policy.py --env OpenCabinetDrawer-v0 --levels 0-9
    python scripts/run_policy.py --env OpenCabinetDoor-v0 --levels 3,7 --camera-size 200x80 --trace
    python scripts/run_policy.py --env PushChair-v0 --split test --levels 0-9
    python scripts/run_policy.py --env MoveBucket-v0 --levels 3,7 --config paper --json out.json
    python scripts/run_policy.py --env OpenCabinetDoor-v0 --objects ../shared/partnet-dev/door --model 11178 \
        --levels 2 --trace-steps

``--objects DIR --model ID`` plays a real model of a folder (as the evaluator's ``--objects``).
``--trace-steps`` prints every step: the opening (or distance), the base (x, y, yaw) and how far
it moved, the finger opening, how far the base stands from where the last IK solve put it (the
base drives at most 0.5 m/s an axis: a growing shortfall means the arm is placed for a base
that is not there), and the tree's active behaviour.

Per episode: success, steps, the task's final info (opening; or distance to the target, tilt,
ball in the bucket, ...), the behavior tree's active path, the failure reason, and act() latency
(p50/p99, IK included; the simulator's own step time is not counted). For our own iteration
only; the evaluator (az_manipulator/evaluation) gives the official numbers. The camera size
defaults to the task's 400x160; smaller images change what the policy sees, so report the size
with any number.
"""
from __future__ import annotations

import argparse
import importlib
import json
import time

import gymnasium as gym
import numpy as np

import az_manipulator  # noqa: F401  (registers the tasks)
from az_manipulator.evaluation.levels import parse_levels
from az_manipulator.obs_format import TASK_ARMS, qpos_from_agent
from az_manipulator.robot_geometry import BASE_XY, BASE_XY_YAW, finger_width

POLICIES = {"OpenCabinetDrawer-v0": "az_manipulator.policies.cabinet:OpenCabinetDrawerPolicy",
            "OpenCabinetDoor-v0": "az_manipulator.policies.cabinet:OpenCabinetDoorPolicy",
            "PushChair-v0": "az_manipulator.policies.chair.policy:PushChairPolicy",
            "MoveBucket-v0": "az_manipulator.policies.bucket.policy:MoveBucketPolicy"}
SCALAR_INFO = ("open_fraction", "target_qpos", "dist_to_target", "tilt")
FLAG_INFO = ("chair_close_to_target", "chair_standing", "chair_static", "ball_in_bucket", "bucket_close_to_target",
             "bucket_standing", "bucket_static")
TRACE_INFO = ("open_fraction", "dist_to_target")  # the one number a trace line shows, the first present


def policy_class(env_name: str):
    module, name = POLICIES[env_name].split(":")
    return getattr(importlib.import_module(module), name)


def _value(v):
    return v.item() if hasattr(v, "item") else v


def _shown(info: dict) -> str:
    """The one number a trace line shows (the first of ``TRACE_INFO`` present), named."""
    key = next((k for k in TRACE_INFO if k in info), None)
    return f"{key} {float(_value(info[key])):.3f}" if key else ""


def _trace_line(steps: int, info: dict, state: str) -> str:
    return f"    step {steps:3d} {_shown(info)}  {state}"


def base_shortfall_m(ik_result, q: np.ndarray) -> float | None:
    """How far the base stands from where the last IK solve put it (None without a solution)."""
    if ik_result is None or getattr(ik_result, "q", None) is None:
        return None
    return float(np.linalg.norm(np.asarray(ik_result.q)[BASE_XY] - q[BASE_XY]))


def step_line(steps: int, info: dict, q: np.ndarray, q_prev: np.ndarray | None, ik_result, state: str) -> str:
    """One ``--trace-steps`` line (see the module's docstring)."""
    moved = 0.0 if q_prev is None else float(np.linalg.norm(q[BASE_XY] - q_prev[BASE_XY]))
    x, y, yaw = q[BASE_XY_YAW]
    short = base_shortfall_m(ik_result, q)
    short_txt = "-" if short is None else f"{short * 100:.1f} cm"
    return (f"    step {steps:3d} {_shown(info)}  base ({x:+.3f}, {y:+.3f}, {yaw:+.3f}) moved {moved * 100:.1f} cm  "
            f"fingers {finger_width(q) * 1000:.1f} mm  base short of IK {short_txt}  {state}")


def run_episode(env, policy, level: int, trace: bool, model: str | None = None, trace_steps: bool = False) -> dict:
    obs, info = env.reset(seed=level, options={"model_id": model} if model else None)
    policy.reset()
    arms = TASK_ARMS[env.spec.id.split("-")[0]]
    q_prev = None
    latencies, steps, state = [], 0, None
    terminated = truncated = False
    while not (terminated or truncated):
        t0 = time.perf_counter()
        action = policy.act(obs)
        latencies.append(time.perf_counter() - t0)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        if trace_steps:
            q = qpos_from_agent(np.asarray(obs["agent"], dtype=np.float64), arms)
            print(step_line(steps, info, q, q_prev, policy.board.get("ik_result", None), policy.behavior_state),
                  flush=True)
            q_prev = q
        elif trace and policy.behavior_state != state:
            state = policy.behavior_state
            print(_trace_line(steps, info, state), flush=True)
    ms = np.array(latencies) * 1000
    result = dict(level=level, model=getattr(env.unwrapped, "model_id", None), success=bool(_value(info["success"])),
                  steps=steps, state=policy.behavior_state, failure=policy.failure_reason,
                  p50_ms=float(np.percentile(ms, 50)), p99_ms=float(np.percentile(ms, 99)), max_ms=float(ms.max()))
    for k in SCALAR_INFO:
        if k in info:
            result[k] = round(float(_value(info[k])), 4)
    for k in FLAG_INFO:
        if k in info:
            result[k] = bool(_value(info[k]))
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="OpenCabinetDrawer-v0", choices=sorted(POLICIES))
    ap.add_argument("--config", default="default", help="policy variant: default | paper")
    ap.add_argument("--levels", default="0-4", help="e.g. 0-9 or 3,7")
    ap.add_argument("--split", default="test", choices=("train", "test"))
    ap.add_argument("--camera-size", default=None, help="WxH, e.g. 200x80 for quick runs (default: 400x160)")
    ap.add_argument("--trace", action="store_true", help="print each change of the tree's active path")
    ap.add_argument("--trace-steps", action="store_true", help="print every step (see above)")
    ap.add_argument("--objects", default=None, help="a folder of real models (PartNet-Mobility layout)")
    ap.add_argument("--model", default=None, help="with --objects: the model id (a subfolder's name) to play")
    ap.add_argument("--json", default=None, help="also write the per-episode results to this file")
    args = ap.parse_args()
    if args.model and not args.objects:
        ap.error("--model needs --objects (the folder that holds it)")

    kwargs = {"split": args.split} if not args.objects else {"objects": args.objects}
    if args.camera_size:
        try:
            kwargs["camera_size"] = tuple(int(v) for v in args.camera_size.lower().split("x"))
        except ValueError:
            ap.error(f"--camera-size must be WxH, e.g. 200x80, got {args.camera_size!r}")
    env = gym.make(args.env, **kwargs)
    policy = policy_class(args.env)(args.env, config=args.config)
    results = []
    for level in parse_levels(args.levels):
        r = run_episode(env, policy, level, args.trace, args.model, args.trace_steps)
        results.append(r)
        infos = " ".join(f"{k} {r[k]}" for k in SCALAR_INFO + FLAG_INFO if k in r)
        print(f"level {level:3d} {r['model']}: success {r['success']} steps {r['steps']} {infos} "
              f"act p50 {r['p50_ms']:.1f} ms p99 {r['p99_ms']:.1f} ms max {r['max_ms']:.1f} ms\n"
              f"    state: {r['state']}\n    failure: {r['failure']}", flush=True)
    env.close()
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    n = len(results)
    rate = np.mean([r["success"] for r in results]) if n else float("nan")
    p50s = [r["p50_ms"] for r in results]
    print(f"success_rate: {rate:.3f} ({sum(r['success'] for r in results)}/{n}) env {args.env} split {args.split} "
          f"config {args.config} camera {args.camera_size or '400x160'}; act p50 median "
          f"{np.median(p50s) if n else float('nan'):.1f} ms, p99 max {max((r['p99_ms'] for r in results), default=float('nan')):.1f} ms")


if __name__ == "__main__":
    main()
