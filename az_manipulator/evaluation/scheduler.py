"""Hands episodes to idle workers and yields records as they come back.

The wall-clock limit of an episode starts when its worker reports ``started`` (env and policy
ready: building a simulator is not the policy's time). A worker past the limit is killed and
replaced; a worker that dies costs the episode it held. Either way the run goes on.
"""
from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass
from typing import Callable, Iterator

from .backend import Backend

SETUP_TIMEOUT_S = 900.0  # making an env (procedural objects, shaders) on a busy CPU, with room to spare
POLL_S = 1.0


@dataclass
class _Busy:
    task: dict
    submitted: float
    started: float | None = None


def failed_record(new_record: Callable[[dict], dict], task: dict, reason: str, type_: str, message: str,
                  wall_time_s: float | None) -> dict:
    record = new_record(task)
    record["error"] = {"where": "worker", "type": type_, "message": message, "reason": reason, "traceback": None}
    record["wall_time_s"] = None if wall_time_s is None else round(wall_time_s, 3)
    return record


def run_tasks(backend: Backend, tasks: list[dict], new_record: Callable[[dict], dict],
              episode_timeout_s: float | None) -> Iterator[dict]:
    pending = deque(tasks)
    busy: dict[int, _Busy] = {}
    idle = list(range(backend.n_workers))
    while pending or busy:
        while idle and pending:
            worker = idle.pop(0)
            busy[worker] = _Busy(pending.popleft(), time.monotonic())
            backend.submit(worker, busy[worker].task)
        for event in backend.poll(_wait_s(busy, episode_timeout_s)):
            job = busy.get(event.worker)
            if event.kind == "died":
                backend.restart(event.worker)
                if job is None:
                    continue
                del busy[event.worker]
                idle.append(event.worker)
                yield failed_record(new_record, job.task, event.payload["reason"], "WorkerDied",
                                    event.payload.get("log_tail", ""), time.monotonic() - (job.started or job.submitted))
            elif job is None:
                continue  # an answer from before a restart
            elif event.kind == "started":
                job.started = time.monotonic()
            elif event.kind == "result":
                del busy[event.worker]
                idle.append(event.worker)
                yield event.payload
        now = time.monotonic()
        for worker, job in list(busy.items()):
            if job.started is not None and episode_timeout_s and now - job.started > episode_timeout_s:
                reason, message = "timeout", f"episode ran past its {episode_timeout_s:g} s wall-clock limit"
            elif job.started is None and now - job.submitted > SETUP_TIMEOUT_S:
                reason, message = "setup timeout", f"env and policy not ready after {SETUP_TIMEOUT_S:g} s"
            else:
                continue
            backend.restart(worker)
            del busy[worker]
            idle.append(worker)
            yield failed_record(new_record, job.task, reason, "Timeout", message + "; worker killed and restarted",
                                now - (job.started or job.submitted))


def _wait_s(busy: dict[int, _Busy], episode_timeout_s: float | None) -> float:
    """Sleep until the next event or the nearest deadline."""
    now = time.monotonic()
    deadlines = [job.started + episode_timeout_s - now for job in busy.values()
                 if job.started is not None and episode_timeout_s]
    return max(0.01, min([POLL_S] + deadlines))
