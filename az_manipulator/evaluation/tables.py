"""Results files and the printed tables, all derived from episode records.

- ``eval_results.csv``: the challenge's file, one row per env and split with the mean of each
  evaluation flag (``success`` among them);
- ``average_metrics.json``: ManiSkill2's file (metric -> mean), keyed by ``env/split``.
"""
from __future__ import annotations

import csv
import json
from collections import Counter, defaultdict
from pathlib import Path

from .metrics import (act_latency_summary, failure_node, failure_reason, flag_means, group_by_task, group_by_variant,
                      task_summary)

CSV_FILE = "eval_results.csv"
METRICS_FILE = "average_metrics.json"
PLACEHOLDER_LABEL = "PLACEHOLDER (not our result)"
ID_COLUMNS = ["env", "split", "policy", "config", "placeholder", "episodes"]


def write_results(records: list[dict], out_dir: str | Path) -> None:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows, metrics = [], {}
    for (env, split), recs in group_by_task(records).items():
        means = flag_means(recs)
        summary = task_summary(recs)
        first = recs[0]
        rows.append({"env": env, "split": split, "policy": first["policy"], "config": first.get("config") or "",
                     "placeholder": summary["placeholder"], "episodes": summary["episodes"], **means})
        metrics[f"{env}/{split}"] = {**means, "episodes": summary["episodes"],
                                     "success_ci95": list(summary["ci95"]), "placeholder": summary["placeholder"],
                                     "policy": first["policy"], "config": first.get("config")}
    flag_columns = ["success"] + sorted({k for row in rows for k in row} - set(ID_COLUMNS) - {"success"})
    _atomic_write(out / CSV_FILE, lambda f: _write_csv(f, rows, ID_COLUMNS + flag_columns))
    _atomic_write(out / METRICS_FILE, lambda f: json.dump(metrics, f, indent=2))


def _write_csv(f, rows, columns) -> None:
    writer = csv.DictWriter(f, fieldnames=columns, restval="")
    writer.writeheader()
    writer.writerows(rows)


def _atomic_write(path: Path, write) -> None:
    """Write beside and rename, so an interrupt never leaves half a results file."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    with tmp.open("w", newline="") as f:
        write(f)
    tmp.replace(path)


def _table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(str(c)) for c in col) for col in zip(header, *rows)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    lines = [fmt.format(*header), fmt.format(*("-" * w for w in widths))]
    lines += [fmt.format(*map(str, row)) for row in rows]
    return "\n".join(lines)


def success_table(records: list[dict]) -> str:
    rows = []
    for (env, split), recs in group_by_task(records).items():
        s = task_summary(recs)
        label = PLACEHOLDER_LABEL if s["placeholder"] else recs[0]["policy"]
        if recs[0].get("config"):
            label += f" [{recs[0]['config']}]"
        lo, hi = s["ci95"]
        lat = act_latency_summary(recs)
        rows.append([env, split, label, s["episodes"], f"{s['success_rate']:.3f}", f"[{lo:.3f}, {hi:.3f}]",
                     s["errors"], f"{lat[0]:.1f} / {lat[1]:.1f}" if lat else "-"])
    return _table(["task", "split", "policy", "episodes", "success", "95% CI (Wilson)", "errors",
                   "act ms p50 / p99 (median / worst episode)"], rows)


def model_table(records: list[dict]) -> str:
    """Success per task, object source and model (real models: every level runs on every model),
    with the most common failure reason."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in records:
        groups[(r["env"], r["split"], r.get("model") or r.get("model_id") or "?")].append(r)
    rows = []
    for (env, split, model), recs in sorted(groups.items()):
        s = task_summary(recs)
        reasons = Counter(failure_reason(r) for r in recs if not r["success"])
        why = reasons.most_common(1)[0][0] if reasons else ""
        rows.append([env, split, model, s["episodes"], f"{s['successes']}/{s['episodes']}", s["errors"],
                     (why or "")[:100]])
    return _table(["task", "objects", "model", "episodes", "success", "errors", "failure reason (most common)"], rows)


def failure_table(records: list[dict]) -> str:
    """Failed episodes per task, split and variant, by the tree node they ended on, with the
    most common reason given for that node."""
    rows = []
    for (env, split, config), recs in group_by_variant(records).items():
        by_node: dict[str, Counter] = defaultdict(Counter)
        for r in recs:
            node = failure_node(r)
            if node is not None:
                by_node[node][failure_reason(r)] += 1
        for node, reasons in sorted(by_node.items(), key=lambda kv: -sum(kv[1].values())):
            example, _ = reasons.most_common(1)[0]
            rows.append([env, split, config, sum(reasons.values()), node, example[:100]])
    if not rows:
        return "no failed episodes"
    return _table(["task", "split", "variant", "episodes", "tree node", "failure reason (most common)"], rows)
