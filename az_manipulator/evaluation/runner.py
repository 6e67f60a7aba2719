"""A whole evaluation: what to run, resuming what is recorded, streaming records to disk."""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from .backend import make_backend
from .episode import base_record
from .tables import write_results
from .results import EpisodeLog, episode_key
from .scheduler import run_tasks
from .worker import WorkerSettings
from ..sim.objects.sources import MANISKILL, PROCEDURAL, describe_objects, folder_model_ids


class BackendStartError(RuntimeError):
    pass


@dataclass
class EvalOptions:
    envs: list[str]
    split: str
    levels: list[int]
    out_dir: Path
    policy: str = "user_solution:UserPolicy"
    config: str | None = None
    workers: int = 1
    backend: str = "process"
    ray_address: str | None = None
    record_video: bool = False
    episode_timeout_s: float | None = None
    camera_size: tuple[int, int] | None = None
    progress: bool = True
    objects: str = "procedural"  # or "maniskill", or an absolute folder of model folders
    object_scale: float | None = None  # real models' scale (default: the task's original mean)
    robot_visual: str | None = None  # None: the task's default


@dataclass
class EvalOutcome:
    records: list[dict]  # every requested episode on record, from this run and earlier ones
    ran: int  # episodes finished by this run
    skipped: int  # requested episodes already on record when the run began
    interrupted: bool = False
    wall_time_s: float = 0.0
    files: dict = field(default_factory=dict)


def requested_tasks(opts: EvalOptions) -> list[dict]:
    """One task per env and level; with a folder of models, one per env, model and level."""
    if opts.objects == PROCEDURAL:
        return [{"env": env, "split": opts.split, "level": level} for env in opts.envs for level in opts.levels]
    source = {"split": describe_objects(opts.objects), "objects": opts.objects, "object_scale": opts.object_scale}
    if opts.objects == MANISKILL:  # as the original challenge: the level draws the model
        return [{"env": env, **source, "level": level} for env in opts.envs for level in opts.levels]
    return [{"env": env, **source, "model": model, "level": level} for env in opts.envs
            for model in folder_model_ids(opts.objects) for level in opts.levels]


def _key(opts: EvalOptions, task: dict) -> tuple:
    return episode_key({**task, "policy": opts.policy, "config": opts.config})


def run_evaluation(opts: EvalOptions) -> EvalOutcome:
    start = time.perf_counter()
    out = Path(opts.out_dir)
    log = EpisodeLog(out)
    wanted = requested_tasks(opts)
    wanted_keys = {_key(opts, t) for t in wanted}
    recorded = {episode_key(r) for r in log.read()}
    todo = [t for t in wanted if _key(opts, t) not in recorded]
    outcome = EvalOutcome(records=[], ran=0, skipped=len(wanted) - len(todo))
    if todo:
        outcome.interrupted = _run(opts, todo, log, outcome)
    log.close()
    outcome.records = [r for r in log.read() if episode_key(r) in wanted_keys]
    write_results(outcome.records, out)
    outcome.wall_time_s = time.perf_counter() - start
    outcome.files = {"episodes": str(log.path), "csv": str(out / "eval_results.csv"),
                     "metrics": str(out / "average_metrics.json")}
    return outcome


def _run(opts: EvalOptions, todo: list[dict], log: EpisodeLog, outcome: EvalOutcome) -> bool:
    settings = WorkerSettings(policy=opts.policy, config=opts.config, camera_size=opts.camera_size,
                              record_video=opts.record_video, video_dir=str(Path(opts.out_dir) / "videos"),
                              robot_visual=opts.robot_visual,
                              sys_path=[str(Path(p).resolve()) if p else str(Path.cwd()) for p in sys.path])
    n_workers = max(1, min(opts.workers, len(todo)))
    backend = make_backend(opts.backend, n_workers, settings, Path(opts.out_dir) / "logs", opts.ray_address)
    bar = _progress_bar(len(todo), opts.progress)
    wins = 0
    interrupted = False

    def new_record(task):
        return base_record(task, opts.policy, opts.config)

    try:
        try:
            backend.start()
        except (ImportError, ConnectionError, OSError, RuntimeError, ValueError) as err:
            backend.close(kill=True)
            raise BackendStartError(f"could not start the {opts.backend} backend: {type(err).__name__}: {err}") from None
        for record in run_tasks(backend, todo, new_record, opts.episode_timeout_s):
            log.append(record)
            outcome.ran += 1
            wins += bool(record["success"])
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(f"success {wins}/{outcome.ran} = {wins / outcome.ran:.0%}")
    except KeyboardInterrupt:
        interrupted = True
    finally:
        try:
            backend.close(kill=interrupted)
        except KeyboardInterrupt:  # a second Ctrl-C while closing: kill, but keep the results
            backend.close(kill=True)
            interrupted = True
        if bar is not None:
            bar.close()
    return interrupted


def _progress_bar(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="episodes", unit="ep", dynamic_ncols=True, file=sys.stderr)
