"""Benchmark the rebuilt tasks: reset time, point-cloud step time at full camera resolution,
state-only step time. Prints `name: value unit` lines; the last line is a one-line summary.

    python scripts/bench_env.py [--env OpenCabinetDrawer-v0 ...] [--steps 40]
    python scripts/bench_env.py --env OpenCabinetDrawer-v0 --objects ../shared/partnet-dev/drawer
    python scripts/bench_env.py --compare-robot-visual [--env ...] [--steps 40]

With real objects (``--objects maniskill`` or a folder of PartNet-Mobility models) level k runs
on model k mod n, and the levels default to one per model; a model that cannot serve the task
(no target) is left out and named. A first reset of a raw model pays its CoACD decomposition
unless the cache holds it.

``--compare-robot-visual`` times the point-cloud step with the full and the light robot
meshes side by side (procedural test objects): both envs at the same level, their steps
interleaved so that load from other processes hits both alike. The last line is
``speedup: X.XXx``, the smallest per-task ratio of the full-mesh step over the light-mesh step.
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
from az_manipulator.sim.objects.partnet import ModelError  # noqa: E402
from az_manipulator.sim.objects.sources import (PROCEDURAL, ObjectSourceError, check_object_source,  # noqa: E402
                                                 describe_objects, object_env_kwargs)


def bench(env_id: str, steps: int, levels: int | None, objects: str = PROCEDURAL,
          object_scale: float | None = None) -> dict:
    out = {}
    kwargs = object_env_kwargs(objects, "test", object_scale)
    env = gym.make(env_id, **kwargs)
    n = env.action_space.shape[0]
    models = [m.model_id for m in env.unwrapped.models] if objects != PROCEDURAL else []
    resets, step_times, skipped, ran, first_ok = [], [], [], [], None
    for level in range(levels if levels is not None else (len(models) or 3)):
        options = {"model_id": models[level % len(models)]} if models else None
        t = time.perf_counter()
        try:
            env.reset(seed=level, options=options)
        except ModelError:  # a real model without the task's target: not benchmarked
            skipped.append(options["model_id"])
            continue
        resets.append(time.perf_counter() - t)
        ran.append(env.unwrapped.model_id)
        first_ok = first_ok or (level, options)
        for _ in range(steps):
            t = time.perf_counter()
            env.step(np.zeros(n, np.float32))
            step_times.append(time.perf_counter() - t)
    env.close()
    if not resets:
        raise SystemExit(f"{env_id}: no model of {objects} serves the task (left out: {', '.join(skipped)})")
    out["reset_median"] = statistics.median(resets)
    out["pointcloud_step_median"] = statistics.median(step_times)
    out["models"], out["skipped"] = len(set(ran)), sorted(set(skipped))
    env = gym.make(env_id, obs_mode="agent", **kwargs)
    env.reset(seed=first_ok[0], options=first_ok[1])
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
    p.add_argument("--levels", type=int, default=None,
                   help="levels to reset (default 3; with real objects one per model)")
    p.add_argument("--objects", default=PROCEDURAL, metavar="SOURCE",
                   help="procedural (default: the test split), maniskill or a folder DIR of PartNet-Mobility "
                        "model folders, as for az-manipulator eval")
    p.add_argument("--object-scale", type=float, default=None, metavar="S",
                   help="scale of real models (default: the original challenge's mean scale of the task)")
    p.add_argument("--compare-robot-visual", action="store_true",
                   help="point-cloud step with full vs light robot meshes, side by side (procedural objects)")
    args = p.parse_args()
    if args.compare_robot_visual:
        if args.objects != PROCEDURAL:
            p.error("--compare-robot-visual runs on the procedural test objects; drop --objects")
        args.env = args.env or list(az_manipulator.TASK_IDS)
        args.levels = args.levels or 3
        return main_compare(args)
    args.env = args.env or ["OpenCabinetDrawer-v0", "OpenCabinetDoor-v0"]
    try:
        objects = check_object_source(args.objects, args.env, args.object_scale)
    except ObjectSourceError as err:
        p.error(str(err))
    summary = []
    for env_id in args.env:
        r = bench(env_id, args.steps, args.levels, objects, args.object_scale)
        if objects != PROCEDURAL:
            print(f"{env_id}.models: {r['models']} models"
                  + (f" (left out, no target: {', '.join(r['skipped'])})" if r["skipped"] else ""))
        print(f"{env_id}.reset_median: {r['reset_median'] * 1e3:.0f} ms")
        print(f"{env_id}.pointcloud_step_median: {r['pointcloud_step_median'] * 1e3:.0f} ms")
        print(f"{env_id}.state_step_mean: {r['state_step_mean'] * 1e3:.1f} ms")
        summary.append(f"{env_id} reset {r['reset_median'] * 1e3:.0f} ms, pc step {r['pointcloud_step_median'] * 1e3:.0f} ms, "
                       f"state step {r['state_step_mean'] * 1e3:.1f} ms")
    on = "" if objects == PROCEDURAL else f" (objects {describe_objects(objects)})"
    print("summary: " + "; ".join(summary) + on)


if __name__ == "__main__":
    main()
