"""``az-manipulator eval`` / ``python -m az_manipulator.evaluation``.

Bad input (a policy that does not import, an unknown env, a malformed level range, a missing
variant) gets one line on stderr naming the bad value and exit code 2. Ctrl-C (or SIGTERM)
stops the workers, then writes the results files from what is already in ``episodes.jsonl``;
the same command later resumes where it stopped.
"""
from __future__ import annotations

import argparse
import os
import re
import signal
import sys
from pathlib import Path

from ..sim.objects.sources import ObjectSourceError, check_object_source
from .envs import ROBOT_VISUALS, SPLITS, EnvSpecError, check_env_id, expand_env_args, short_name
from .levels import LevelSpecError, parse_levels, read_level_file
from .policy_loading import PolicyFactory, PolicySpecError
from .variants import VariantError, find_variant

PROG = "az-manipulator eval"
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


class BadInput(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse would print the usage too; one line is clearer
        raise BadInput(message)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Evaluate a policy over levels of the challenge tasks.")
    p.add_argument("--env", nargs="+", required=True, metavar="ID",
                   help="env ids (OpenCabinetDrawer-v0 ...), comma- or space-separated, or 'all'")
    p.add_argument("--split", choices=SPLITS, default="train",
                   help="split of the procedural objects (default train); ignored with other --objects")
    p.add_argument("--objects", default="procedural", metavar="SOURCE",
                   help="procedural (default: our generated objects), maniskill (the original challenge's "
                        "training objects from ManiSkill3's download in $MS_ASSET_DIR), or a folder DIR of "
                        "PartNet-Mobility model folders: then every level runs on every model")
    p.add_argument("--object-scale", type=positive_scale_arg, default=None, metavar="S",
                   help="scale of real models (default: the original challenge's mean scale of the task, "
                        "or each maniskill model's own)")
    lv = p.add_mutually_exclusive_group()
    lv.add_argument("--levels", default=None, help="levels, e.g. 0-99 or 3,5,7-9 (default 0-99)")
    lv.add_argument("--level-list", metavar="FILE", help="file of levels/ranges, one or more a line")
    p.add_argument("--policy", default="user_solution:UserPolicy", help="module:Class (default %(default)s)")
    p.add_argument("--config", default=None, metavar="NAME",
                   help="policy variant: default, paper, or a YAML file (base: default plus what differs); passed to the policy as config=NAME")
    p.add_argument("--workers", type=_positive_int, default=1, help="parallel workers (default 1)")
    p.add_argument("--backend", choices=("process", "ray"), default="process")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="join this Ray cluster (default: start a local one with num_cpus=workers)")
    p.add_argument("--out", default="results/eval", metavar="DIR",
                   help="results folder; re-running into it resumes (default %(default)s)")
    p.add_argument("--record-video", action="store_true", help="write DIR/videos/<env>_<split>_<level>.mp4")
    p.add_argument("--episode-timeout", type=_positive_float, default=1800.0, metavar="SECONDS",
                   help="wall-clock limit per episode; its worker is killed past it (default %(default)g)")
    p.add_argument("--camera-size", type=camera_size_arg, default=None, metavar="WxH",
                   help="camera resolution, for tests (default: the challenge's 400x160)")
    p.add_argument("--robot-visual", choices=ROBOT_VISUALS, default=None,
                   help="robot visual meshes: light (decimated, the tasks' default) or full (as shipped)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _positive_int(text: str) -> int:
    if not re.fullmatch(r"\d+", text.strip()) or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return int(text)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def positive_scale_arg(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive scale such as 0.5, got {text!r}")
    return value


def camera_size_arg(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m or min(int(m.group(1)), int(m.group(2))) < 1:
        raise argparse.ArgumentTypeError(f"expected WxH such as 400x160, got {text!r}")
    return int(m.group(1)), int(m.group(2))


def options_from_args(args):
    from .runner import EvalOptions

    envs = expand_env_args(args.env)
    for env_id in envs:
        check_env_id(env_id)
    levels = read_level_file(args.level_list) if args.level_list else parse_levels(args.levels or "0-99")
    factory = PolicyFactory(args.policy, args.config)
    for env_id in envs:
        factory.check(short_name(env_id))
        if args.config is not None:
            find_variant(args.config, env_id)
    objects = check_object_source(args.objects, envs, args.object_scale)
    return EvalOptions(envs=envs, split=args.split, levels=levels, out_dir=Path(args.out), policy=args.policy,
                       objects=objects, object_scale=args.object_scale,
                       config=args.config, workers=args.workers, backend=args.backend, ray_address=args.ray_address,
                       record_video=args.record_video, episode_timeout_s=args.episode_timeout,
                       camera_size=args.camera_size, progress=not args.no_progress,
                       robot_visual=args.robot_visual)


def _sigterm_as_interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if "" not in sys.path and os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())  # as `python -m` would: user_solution.py beside the caller
    try:
        args = build_parser().parse_args(argv)
        opts = options_from_args(args)
    except (BadInput, EnvSpecError, LevelSpecError, PolicySpecError, VariantError, ObjectSourceError) as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from .tables import failure_table, model_table, success_table
    from .runner import BackendStartError, run_evaluation

    previous = signal.signal(signal.SIGTERM, _sigterm_as_interrupt)
    try:
        outcome = run_evaluation(opts)
    except BackendStartError as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    finally:
        signal.signal(signal.SIGTERM, previous)
    state = "interrupted" if outcome.interrupted else "done"
    print(f"{state}: {outcome.ran} episodes run, {outcome.skipped} already recorded, "
          f"{len(outcome.records)} on record for this selection ({outcome.wall_time_s:.1f} s)")
    print()
    print(success_table(outcome.records))
    print()
    print(failure_table(outcome.records))
    print()
    if any(r.get("model") for r in outcome.records):
        print(model_table(outcome.records))
        print()
    print(f"results: {outcome.files['episodes']}, {outcome.files['csv']}, {outcome.files['metrics']}")
    return EXIT_INTERRUPTED if outcome.interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
