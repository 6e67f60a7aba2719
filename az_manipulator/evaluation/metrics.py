"""Aggregates of episode records: flag means, success rates with Wilson intervals, reasons."""
from __future__ import annotations

import math
import re
from collections import defaultdict

Z95 = 1.959963984540054


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate (sound for small n and rates near 0 or 1)."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def group_by_task(records: list[dict]) -> dict[tuple[str, str], list[dict]]:
    groups: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for r in records:
        groups[(r["env"], r["split"])].append(r)
    return {k: sorted(v, key=lambda r: r["level"]) for k, v in sorted(groups.items())}


def flag_means(records: list[dict]) -> dict[str, float]:
    """Mean of every flag over the episodes that report it; ``success`` over all episodes
    (an episode that crashed or timed out counts as a failure)."""
    sums: dict[str, float] = defaultdict(float)
    counts: dict[str, int] = defaultdict(int)
    for r in records:
        for key, value in (r.get("flags") or {}).items():
            if key == "success" or value is None:
                continue
            sums[key] += float(value)
            counts[key] += 1
    means = {"success": sum(bool(r["success"]) for r in records) / len(records) if records else 0.0}
    means.update({k: sums[k] / counts[k] for k in sorted(sums)})
    return means


def task_summary(records: list[dict]) -> dict:
    n = len(records)
    wins = sum(bool(r["success"]) for r in records)
    lo, hi = wilson_interval(wins, n)
    return {"episodes": n, "successes": wins, "success_rate": wins / n if n else 0.0, "ci95": (lo, hi),
            "errors": sum(r.get("error") is not None for r in records),
            "placeholder": any(r.get("placeholder") for r in records)}


def failure_reason(record: dict) -> str | None:
    """Why an unsuccessful episode failed: the error, else what the policy said, else its state."""
    if record.get("success"):
        return None
    error = record.get("error")
    if error:
        return error.get("reason") or error.get("type") or "error"
    if record.get("failure_reason"):
        return str(record["failure_reason"])
    if record.get("behavior_state") is not None:
        return f"ended in state {record['behavior_state']}"
    return "not solved (policy gave no reason)"


def failure_node(record: dict) -> str | None:
    """The behavior-tree node a failed episode is tagged by: the node its failure reason names
    first (the failing node, or the node active at the end), else the error's kind."""
    reason = failure_reason(record)
    if reason is None:
        return None
    if record.get("error"):
        return reason.split(":")[0].strip() or "error"
    reason = reason.removeprefix("in ").removeprefix("ended in state ")
    return re.split(r"[:(]| after ", reason, maxsplit=1)[0].strip().split(" > ")[-1] or reason


def act_latency_summary(records: list[dict]) -> tuple[float, float] | None:
    """(median episode p50, worst episode p99) of act() in ms, over the episodes that timed it."""
    lat = [r["act_latency"] for r in records if r.get("act_latency")]
    if not lat:
        return None
    p50s = sorted(x["p50_ms"] for x in lat)
    mid = len(p50s) // 2
    median = p50s[mid] if len(p50s) % 2 else (p50s[mid - 1] + p50s[mid]) / 2
    return median, max(x["p99_ms"] for x in lat)


def group_by_variant(records: list[dict]) -> dict[tuple[str, str, str], list[dict]]:
    groups: dict[tuple[str, str, str], list[dict]] = defaultdict(list)
    for r in records:
        groups[(r["env"], r["split"], r.get("config") or "-")].append(r)
    return dict(sorted(groups.items()))
