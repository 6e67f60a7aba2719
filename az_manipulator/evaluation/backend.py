"""What the scheduler needs from a backend: start workers, hand one a task, hear back."""
from __future__ import annotations

from typing import NamedTuple, Protocol


class Event(NamedTuple):
    worker: int
    kind: str  # "started" (env and policy ready, episode clock starts) | "result" | "died"
    payload: dict


class Backend(Protocol):
    name: str
    n_workers: int

    def start(self) -> None: ...

    def submit(self, worker: int, task: dict) -> None: ...

    def poll(self, timeout: float) -> list[Event]: ...

    def restart(self, worker: int) -> None:
        """Kill the worker (mid-episode if need be) and start a fresh one in its place."""

    def close(self, kill: bool = False) -> None: ...


def make_backend(name: str, n_workers: int, settings, log_dir, ray_address: str | None = None) -> Backend:
    if name == "process":
        from .process_backend import ProcessBackend

        return ProcessBackend(n_workers, settings, log_dir)
    if name == "ray":
        from .ray_backend import RayBackend

        return RayBackend(n_workers, settings, ray_address)
    raise ValueError(f"unknown backend {name!r}")
