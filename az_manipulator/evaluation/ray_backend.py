"""Ray actors as workers: one actor per worker, each owning one simulator.

Without an address a local Ray is started with ``num_cpus = workers``; with ``--ray-address``
the actors join that cluster (its nodes need this package installed). Thread pinning reaches
the actors through ``runtime_env.env_vars``, which Ray sets before the actor's interpreter
starts. A task is two actor calls, ``prepare`` then ``run``, so the episode clock can start
when the env is ready, as with the process backend.
"""
from __future__ import annotations

from .backend import Event
from .worker import PINNED_THREADS, EpisodeWorker, WorkerSettings


class EpisodeActor:
    """The actor body (wrapped by ``ray.remote`` at start, so importing this needs no Ray)."""

    def __init__(self, settings_json: str):
        self.worker = EpisodeWorker(WorkerSettings.from_json(settings_json))

    def prepare(self, task: dict) -> dict:
        self.worker.prepare(task)
        return task

    def run(self, task: dict) -> dict:
        return self.worker.run(task)


class RayBackend:
    name = "ray"

    def __init__(self, n_workers: int, settings: WorkerSettings, address: str | None = None):
        self.n_workers = n_workers
        self.settings = settings
        self.address = address
        self._started_ray = False
        self._actors: dict = {}
        self._refs: dict = {}  # ObjectRef -> (worker, event kind)

    def start(self) -> None:
        import ray

        if not ray.is_initialized():
            if self.address:
                ray.init(address=self.address, log_to_driver=False)
            else:
                ray.init(num_cpus=self.n_workers, include_dashboard=False, log_to_driver=False)
            self._started_ray = True
        self._remote_cls = ray.remote(num_cpus=1, max_restarts=0)(EpisodeActor)
        for i in range(self.n_workers):
            self._spawn(i)

    def _spawn(self, i: int) -> None:
        env_vars = dict(PINNED_THREADS)
        self._actors[i] = self._remote_cls.options(runtime_env={"env_vars": env_vars}).remote(
            self.settings.to_json())

    def submit(self, worker: int, task: dict) -> None:
        actor = self._actors[worker]
        self._refs[actor.prepare.remote(task)] = (worker, "started")
        self._refs[actor.run.remote(task)] = (worker, "result")

    def poll(self, timeout: float) -> list[Event]:
        import ray

        if not self._refs:
            return []
        refs = list(self._refs)
        ready, rest = ray.wait(refs, num_returns=1, timeout=timeout)
        if ready and rest:
            more, _ = ray.wait(rest, num_returns=len(rest), timeout=0)
            ready += more
        # "started" before "result" of the same worker, whatever order ray.wait gave
        ready.sort(key=lambda ref: self._refs[ref][1] != "started")
        events, dead = [], set()
        for ref in ready:
            worker, kind = self._refs.pop(ref)
            if worker in dead:
                continue
            try:
                events.append(Event(worker, kind, ray.get(ref)))
            except ray.exceptions.RayError as err:
                dead.add(worker)
                self._forget(worker)
                events.append(Event(worker, "died", {"reason": f"ray actor died ({type(err).__name__})",
                                                     "log_tail": str(err)[-3000:]}))
        return events

    def _forget(self, worker: int) -> None:
        for ref in [r for r, (w, _) in self._refs.items() if w == worker]:
            del self._refs[ref]

    def restart(self, worker: int) -> None:
        import ray

        self._forget(worker)
        ray.kill(self._actors.pop(worker), no_restart=True)
        self._spawn(worker)

    def close(self, kill: bool = False) -> None:
        if not self._actors and not self._started_ray:
            return  # never started (or closed already)
        import ray

        for actor in self._actors.values():
            try:
                ray.kill(actor, no_restart=True)
            except Exception:  # noqa: BLE001 - already gone
                pass
        self._actors.clear()
        self._refs.clear()
        if self._started_ray:
            ray.shutdown()
            self._started_ray = False
