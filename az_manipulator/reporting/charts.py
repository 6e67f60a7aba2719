"""Matplotlib charts of evaluation records, written as PNG files."""
from __future__ import annotations

from collections import Counter, defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..evaluation.metrics import failure_reason  # noqa: E402


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def short_reason(reason: str, width: int = 48) -> str:
    """The tree node (text before the first colon) is the category; long texts are cut."""
    head = reason.split(":", 1)[0].strip() if ":" in reason else reason
    return head if len(head) <= width else head[: width - 1] + "…"


def success_per_object(runs: dict[str, list[dict]], env: str, split: str, path: Path) -> Path:
    """Grouped bars: success rate per object, one bar per run (variant or version)."""
    objects = sorted({r["model_id"] or "?" for recs in runs.values() for r in recs
                      if r["env"] == env and r["split"] == split})
    fig, ax = plt.subplots(figsize=(max(6, 0.45 * len(objects) * max(1, len(runs))), 3.6))
    width = 0.8 / max(1, len(runs))
    for i, (name, recs) in enumerate(runs.items()):
        by_obj = defaultdict(list)
        for r in recs:
            if r["env"] == env and r["split"] == split:
                by_obj[r["model_id"] or "?"].append(bool(r["success"]))
        rates = [np.mean(by_obj[o]) if by_obj[o] else 0.0 for o in objects]
        counts = [len(by_obj[o]) for o in objects]
        bars = ax.bar(np.arange(len(objects)) + i * width, rates, width, label=name)
        for b, n in zip(bars, counts):
            ax.text(b.get_x() + b.get_width() / 2, b.get_height() + 0.02, str(n), ha="center", fontsize=7)
    ax.set_xticks(np.arange(len(objects)) + width * (len(runs) - 1) / 2)
    ax.set_xticklabels(objects, rotation=60, ha="right", fontsize=8)
    ax.set_ylim(0, 1.12)
    ax.set_ylabel("success rate")
    ax.set_title(f"{env} ({split}): success per object (numbers: episodes)")
    if len(runs) > 1:
        ax.legend(fontsize=8)
    return _save(fig, path)


def failure_reasons(runs: dict[str, list[dict]], env: str, path: Path) -> Path | None:
    """Stacked bars: failed episodes per run, split by the behavior-tree node that failed."""
    counts = {name: Counter(short_reason(x) for x in map(failure_reason, recs) if x)
              for name, recs in ((n, [r for r in rs if r["env"] == env]) for n, rs in runs.items())}
    reasons = sorted({k for c in counts.values() for k in c})
    if not reasons:
        return None
    fig, ax = plt.subplots(figsize=(max(5, 1.6 * len(runs) + 3), 3.8))
    bottom = np.zeros(len(runs))
    names = list(runs)
    cmap = plt.get_cmap("tab20")
    for k, reason in enumerate(reasons):
        vals = np.array([counts[n].get(reason, 0) for n in names], float)
        ax.bar(names, vals, bottom=bottom, label=reason, color=cmap(k % 20))
        bottom += vals
    ax.set_ylabel("failed episodes")
    ax.set_title(f"{env}: failure reasons by tree node")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return _save(fig, path)


def latency_histogram(runs: dict[str, list[dict]], path: Path) -> Path | None:
    """Histogram of per-episode act() latency (p50 and p99 of each episode)."""
    fig, ax = plt.subplots(figsize=(6.5, 3.4))
    drawn = False
    for name, recs in runs.items():
        stats = [r["act_latency"] for r in recs if r.get("act_latency")]
        if not stats:
            continue
        p50 = [s["p50_ms"] for s in stats]
        p99 = [s["p99_ms"] for s in stats]
        bins = np.logspace(np.log10(max(1e-3, min(p50))), np.log10(max(p99) + 1e-3), 30)
        ax.hist(p50, bins=bins, alpha=0.6, label=f"{name} p50")
        ax.hist(p99, bins=bins, alpha=0.4, label=f"{name} p99", histtype="step", linewidth=2)
        drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xscale("log")
    ax.set_xlabel("act() latency per episode (ms)")
    ax.set_ylabel("episodes")
    ax.legend(fontsize=8)
    return _save(fig, path)
