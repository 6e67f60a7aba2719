"""Policies that take their worker down, for test_evaluator_faults.py (no tests here). Workers
import this module by name, so it must stay importable on its own. Each misbehaves on level 1
only, from its second step, and plays zero actions elsewhere (the fake env of
test_evaluation_support.py: ``obs['agent'][0]`` is the level)."""
from __future__ import annotations

import os
import time
from pathlib import Path

from test_evaluation_support import AgentZeroPolicy, level_of

FAULT_LEVEL = 1
PID_FILE_VAR = "AZ_FAULT_PID_FILE"  # where KilledFromOutsidePolicy says which process to kill


class _OnLevel1(AgentZeroPolicy):
    def act(self, obs):
        action = super().act(obs)
        if level_of(obs) == FAULT_LEVEL and self.steps == 2:
            self.misbehave()
        return action

    def misbehave(self) -> None:
        raise NotImplementedError


class AbortPolicy(_OnLevel1):
    """As native code failing an assertion does (Drake's SetPositions on a NaN did)."""

    def misbehave(self) -> None:
        os.abort()


class SleepForeverPolicy(_OnLevel1):
    """Hangs: only the episode timeout ends it."""

    def misbehave(self) -> None:
        time.sleep(3600)


class KilledFromOutsidePolicy(_OnLevel1):
    """Writes its worker's pid where the test watches for it, then waits to be SIGKILLed (as the
    kernel's out-of-memory killer would)."""

    def misbehave(self) -> None:
        path = Path(os.environ[PID_FILE_VAR])
        path.with_suffix(".tmp").write_text(str(os.getpid()))
        path.with_suffix(".tmp").rename(path)  # the watcher never reads half a number
        time.sleep(120)
