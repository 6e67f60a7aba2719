"""Worker subprocesses: the unit that can be killed when an episode overruns its time.

Each worker is ``python -m az_manipulator.evaluation.worker`` with its thread pinning in the
environment from the start (set later, numpy/lavapipe would already run 4x slower). Tasks go
down its stdin; events come back on a pipe of their own, read with a selector so the main
process waits on all workers at once. Worker output goes to ``<out>/logs/worker-<i>.log``.
"""
from __future__ import annotations

import json
import os
import selectors
import signal
import subprocess
import sys
from pathlib import Path

from .backend import Event
from .worker import PINNED_THREADS, WorkerSettings

LOG_TAIL_CHARS = 3000


def exit_description(code: int | None) -> str:
    """``exit code 3``, or ``killed by SIGABRT`` for a process a signal ended (negative code)."""
    if code is not None and code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


class _Proc:
    def __init__(self, index: int, settings: WorkerSettings, log_path: Path):
        read_fd, write_fd = os.pipe()
        env = os.environ.copy()
        env.update(PINNED_THREADS)
        env["PYTHONPATH"] = os.pathsep.join([p for p in settings.sys_path if p] +
                                            [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
        self.log_path = log_path
        with log_path.open("ab") as log:
            self.popen = subprocess.Popen(
                [sys.executable, "-m", "az_manipulator.evaluation.worker", settings.to_json(), str(write_fd)],
                stdin=subprocess.PIPE, stdout=log, stderr=subprocess.STDOUT, pass_fds=(write_fd,), env=env,
                start_new_session=True)  # Ctrl-C reaches the main process only; it decides
        os.close(write_fd)
        self.index = index
        self.fd = read_fd
        self.buffer = b""

    def send(self, msg: dict) -> bool:
        try:
            self.popen.stdin.write((json.dumps(msg) + "\n").encode())
            self.popen.stdin.flush()
            return True
        except (BrokenPipeError, OSError, ValueError):
            return False

    def log_tail(self) -> str:
        try:
            return self.log_path.read_text(errors="replace")[-LOG_TAIL_CHARS:]
        except OSError:
            return ""

    def kill(self) -> None:
        if self.popen.poll() is None:
            self.popen.kill()
        self.popen.wait()
        self._close_pipes()

    def stop(self, grace_s: float = 10.0) -> None:
        self.send({"op": "stop"})
        try:
            self.popen.stdin.close()
        except OSError:
            pass
        try:
            self.popen.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            self.popen.kill()
            self.popen.wait()
        self._close_pipes()

    def _close_pipes(self) -> None:
        try:
            self.popen.stdin.close()
        except OSError:
            pass
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


class ProcessBackend:
    name = "process"

    def __init__(self, n_workers: int, settings: WorkerSettings, log_dir: str | Path):
        self.n_workers = n_workers
        self.settings = settings
        self.log_dir = Path(log_dir)
        self._procs: dict[int, _Proc] = {}
        self._selector = selectors.DefaultSelector()
        self._queued: list[Event] = []

    def start(self) -> None:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        for i in range(self.n_workers):
            self._spawn(i)

    def _spawn(self, i: int) -> None:
        proc = _Proc(i, self.settings, self.log_dir / f"worker-{i}.log")
        self._procs[i] = proc
        self._selector.register(proc.fd, selectors.EVENT_READ, i)

    def submit(self, worker: int, task: dict) -> None:
        if not self._procs[worker].send({"op": "run", "task": task}):
            self._queued.append(self._died(worker))

    def _died(self, worker: int) -> Event:
        proc = self._procs[worker]
        reason = f"worker process died ({exit_description(proc.popen.poll())})"
        return Event(worker, "died", {"reason": reason, "log_tail": proc.log_tail()})

    def poll(self, timeout: float) -> list[Event]:
        events, self._queued = self._queued, []
        if events:
            timeout = 0
        for key, _ in self._selector.select(timeout):
            worker = key.data
            proc = self._procs[worker]
            chunk = os.read(proc.fd, 1 << 16)
            if not chunk:  # EOF: the worker is gone
                self._selector.unregister(proc.fd)
                proc.popen.wait()
                events.append(self._died(worker))
                continue
            proc.buffer += chunk
            *lines, proc.buffer = proc.buffer.split(b"\n")
            for line in lines:
                msg = json.loads(line)
                payload = msg.get("record", msg.get("task"))
                events.append(Event(worker, msg["event"], payload))
        return events

    def restart(self, worker: int) -> None:
        proc = self._procs.pop(worker)
        try:
            self._selector.unregister(proc.fd)
        except (KeyError, ValueError):
            pass
        proc.kill()
        self._spawn(worker)

    def close(self, kill: bool = False) -> None:
        for worker, proc in list(self._procs.items()):
            try:
                self._selector.unregister(proc.fd)
            except Exception:  # noqa: BLE001 - already unregistered, or closing a second time
                pass
            proc.kill() if kill else proc.stop()
            del self._procs[worker]
        self._selector.close()
