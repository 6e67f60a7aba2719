"""Level selections: ``0-99``, ``3,5,7-9`` or a file of such items (one or more a line)."""
from __future__ import annotations

import re
from pathlib import Path

_ITEM = re.compile(r"^(\d+)(?:-(\d+))?$")


class LevelSpecError(ValueError):
    pass


def parse_levels(text: str) -> list[int]:
    """Sorted unique levels of a comma-separated list of integers and inclusive ranges."""
    items = [t.strip() for t in text.split(",")]
    if not any(items):
        raise LevelSpecError(f"empty level range {text!r}")
    levels: set[int] = set()
    for item in items:
        m = _ITEM.match(item)
        if not m:
            raise LevelSpecError(f"malformed level range {item!r} in {text!r} (expected e.g. 0-99 or 3,5,7-9)")
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) is not None else lo
        if hi < lo:
            raise LevelSpecError(f"level range {item!r} ends before it starts")
        levels.update(range(lo, hi + 1))
    return sorted(levels)


def read_level_file(path: str | Path) -> list[int]:
    """Levels from a file: items separated by commas, blanks or new lines; ``#`` starts a comment."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as err:
        raise LevelSpecError(f"cannot read level list {str(p)!r}: {err.strerror}") from None
    lines = [line.split("#", 1)[0] for line in text.splitlines()]
    items = [tok for line in lines for tok in re.split(r"[\s,]+", line) if tok]
    if not items:
        raise LevelSpecError(f"level list {str(p)!r} names no level")
    try:
        return parse_levels(",".join(items))
    except LevelSpecError as err:
        raise LevelSpecError(f"{p}: {err}") from None
