"""The worker side: one simulator, one policy, episodes one after another.

:class:`EpisodeWorker` is shared by both backends. Run as a module it is the process backend's
worker: tasks arrive as JSON lines on stdin, ``started`` / ``result`` events leave as JSON
lines on the file descriptor named on the command line (stdout stays free for library noise).
The parent sets the thread pinning (:data:`PINNED_THREADS`) in the environment, because the
package import below already loads numpy.
"""
from __future__ import annotations

import json
import os
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

# One BLAS / OpenMP / lavapipe thread per worker: the workers are the parallelism.
PINNED_THREADS = {"OMP_NUM_THREADS": "1", "LP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                  "OPENBLAS_NUM_THREADS": "1"}


@dataclass
class WorkerSettings:
    policy: str
    config: str | None = None
    camera_size: tuple[int, int] | None = None
    record_video: bool = False
    video_dir: str | None = None
    sys_path: list[str] = field(default_factory=list)
    robot_visual: str | None = None

    def to_json(self) -> str:
        return json.dumps(asdict(self))

    @classmethod
    def from_json(cls, text: str) -> "WorkerSettings":
        return cls(**json.loads(text))


class _SetupFailed(Exception):
    def __init__(self, where: str, cause: BaseException):
        super().__init__(where)
        self.where, self.cause = where, cause


class EpisodeWorker:
    def __init__(self, settings: WorkerSettings):
        self.settings = settings
        extra = [p for p in settings.sys_path if p not in sys.path]
        sys.path[:0] = extra  # import what the main process could import (user_solution, test fakes)
        self._factory = None
        self._key = None
        self._env = None
        self._policy = None
        self._setup_error: tuple | None = None

    # ------------------------------------------------------------------ setup
    def prepare(self, task: dict) -> None:
        """Make the env and policy for ``task`` ready, so that the episode's clock starts after."""
        try:
            self._ensure(task)
        except _SetupFailed as failed:
            self._setup_error = (self._task_key(task), failed)

    @staticmethod
    def _task_key(task: dict):
        return task["env"], task["split"], task.get("objects"), task.get("object_scale")

    def _ensure(self, task: dict) -> None:
        from .envs import make_env, short_name
        from .policy_loading import MANISKILL2, PolicyFactory

        key = self._task_key(task)
        if key != self._key:
            self._drop_env()
            self._policy = None
            self._key = key
        name = short_name(task["env"])
        s = self.settings
        try:
            if self._factory is None:
                self._factory = PolicyFactory(s.policy, s.config)
            if self._policy is None and self._factory.interface != MANISKILL2:
                self._policy = self._factory.build_challenge(name)
        except Exception as err:  # noqa: BLE001
            raise _SetupFailed("policy_init", err) from err
        try:
            if self._env is None:
                mode = self._policy.obs_mode if self._policy else self._factory.declared_obs_mode(name)
                self._env = make_env(task["env"], task["split"], mode, s.camera_size, s.record_video,
                                     objects=task.get("objects"), object_scale=task.get("object_scale"),
                                     robot_visual=s.robot_visual)
        except Exception as err:  # noqa: BLE001
            self._drop_env()
            raise _SetupFailed("env_init", err) from err
        try:
            if self._policy is None:
                self._policy = self._factory.build_maniskill2(name, self._env.observation_space,
                                                              self._env.action_space)
        except Exception as err:  # noqa: BLE001
            raise _SetupFailed("policy_init", err) from err

    def _drop_env(self) -> None:
        if self._env is not None:
            try:
                self._env.close()
            except Exception:  # noqa: BLE001 - a broken simulator may fail to close too
                pass
        self._env = None

    # ------------------------------------------------------------------ episodes
    def run(self, task: dict) -> dict:
        from .episode import POLICY_PHASES, SIMULATOR_PHASES, base_record, describe_error, run_episode
        from .envs import short_name

        s = self.settings
        record = base_record(task, s.policy, s.config)
        try:
            if self._setup_error is not None and self._setup_error[0] == self._task_key(task):
                raise self._setup_error[1]
            self._ensure(task)
        except _SetupFailed as failed:
            record["error"] = describe_error(failed.where, failed.cause)
            record["error"]["reason"] = f"{failed.where} failed: {type(failed.cause).__name__}"
            return record
        finally:
            self._setup_error = None
        video = None
        if s.record_video and s.video_dir:
            from .video import EpisodeVideo

            model = f"_{task['model']}" if task.get("model") else ""
            split = task["split"].replace(":", "-")
            path = Path(s.video_dir) / f"{short_name(task['env'])}_{split}{model}_{task['level']}.mp4"
            video = EpisodeVideo(path)
            record["video"] = str(path)
        try:
            run_episode(self._env, self._policy, task, record, video)
        finally:
            if video is not None:
                video.close()
        where = (record["error"] or {}).get("where")
        if where in SIMULATOR_PHASES:
            self._drop_env()  # the next episode gets a fresh simulator
        elif where in POLICY_PHASES:
            self._policy = None  # and a fresh policy after it raised
        return record

    def close(self) -> None:
        self._drop_env()


def main(argv: list[str] | None = None) -> int:
    from .results import dumps

    argv = sys.argv[1:] if argv is None else argv
    settings = WorkerSettings.from_json(argv[0])
    events = os.fdopen(int(argv[1]), "w", buffering=1)
    worker = EpisodeWorker(settings)
    for line in sys.stdin:
        msg = json.loads(line)
        if msg.get("op") != "run":
            break
        task = msg["task"]
        worker.prepare(task)
        events.write(dumps({"event": "started", "task": task}) + "\n")
        record = worker.run(task)
        events.write(dumps({"event": "result", "task": task, "record": record}) + "\n")
    worker.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
