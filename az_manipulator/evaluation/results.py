"""``episodes.jsonl``: one record per finished episode, appended and synced as it ends, so a
killed run loses at most the episodes in flight. It is the single source of every summary."""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

EPISODES_FILE = "episodes.jsonl"


def _finite(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def dumps(obj) -> str:
    """Strict JSON (NaN -> null) on one line."""
    return json.dumps(_finite(obj), default=str, allow_nan=False)


def episode_key(record: dict) -> tuple:
    """What makes an episode the same episode again when a run resumes (records from before
    real objects existed have no ``objects`` / ``model``: procedural, level-drawn)."""
    return (record["env"], record["split"], int(record["level"]), record["policy"], record.get("config"),
            record.get("objects") or "procedural", record.get("model"), record.get("object_scale"))


class EpisodeLog:
    def __init__(self, out_dir: str | Path):
        self.path = Path(out_dir) / EPISODES_FILE
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = None

    def read(self) -> list[dict]:
        """All complete records; a line cut short by a kill is skipped. A key recorded twice
        keeps its last record."""
        if not self.path.exists():
            return []
        by_key: dict[tuple, dict] = {}
        with self.path.open() as f:
            for line in f:
                try:
                    record = json.loads(line)
                    by_key[episode_key(record)] = record
                except (json.JSONDecodeError, KeyError, TypeError, ValueError):
                    continue
        return list(by_key.values())

    def append(self, record: dict) -> None:
        if self._file is None:
            self._file = self.path.open("a")
            if self._file.tell() > 0 and not self._ends_with_newline():
                self._file.write("\n")  # a previous run was killed mid-line
        self._file.write(dumps(record) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def _ends_with_newline(self) -> bool:
        with self.path.open("rb") as f:
            f.seek(-1, os.SEEK_END)
            return f.read(1) == b"\n"

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
