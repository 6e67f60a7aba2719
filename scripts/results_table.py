"""Markdown tables of evaluation results for the README: success with 95 % Wilson intervals and
act() latency per task x split x variant, failures by tree node, and success per object.

    python scripts/results_table.py runs/test_default runs/test_paper runs/train_default

Each argument is an ``az-manipulator eval --out`` folder (its ``episodes.jsonl``). Latency comes
from each episode's own record (``act_latency``: p50/p99 over that episode's act() calls, on the
worker's one pinned core): the table gives the median episode p50 and the worst episode p99.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter, defaultdict
from pathlib import Path

from az_manipulator.evaluation.metrics import act_latency_summary, failure_node, group_by_variant, task_summary
from az_manipulator.evaluation.results import EpisodeLog



def load(dirs: list[Path]) -> list[dict]:
    records = []
    for d in dirs:
        if not (d / "episodes.jsonl").exists():
            raise FileNotFoundError(f"{d}: no episodes.jsonl (not an eval --out folder)")
        records += EpisodeLog(d).read()
    return records


def success_rows(records: list[dict]) -> list[str]:
    lines = ["| task | split | variant | episodes | success | 95 % CI | act p50 (median episode) | act p99 (worst episode) |",
             "|---|---|---|---|---|---|---|---|"]
    for (env, split, config), recs in group_by_variant(records).items():
        s = task_summary(recs)
        lat = act_latency_summary(recs)
        p50, p99 = (f"{lat[0]:.1f} ms", f"{lat[1]:.1f} ms") if lat else ("-", "-")
        lo, hi = s["ci95"]
        lines.append(f"| {env} | {split} | {config} | {s['episodes']} | {s['successes']}/{s['episodes']} = "
                     f"{s['success_rate']:.3f} | [{lo:.3f}, {hi:.3f}] | {p50} | {p99} |")
    return lines


def failure_rows(records: list[dict]) -> list[str]:
    lines = ["| task | split | variant | failed episodes | tree node at the end (count) |", "|---|---|---|---|---|"]
    for (env, split, config), recs in group_by_variant(records).items():
        nodes = Counter(n for n in map(failure_node, recs) if n is not None)
        if nodes:
            lines.append(f"| {env} | {split} | {config} | {sum(nodes.values())} | "
                         + ", ".join(f"{n} ({c})" for n, c in nodes.most_common()) + " |")
    return lines


def per_object_rows(records: list[dict]) -> list[str]:
    lines = ["| task | split | variant | object: successes/episodes |", "|---|---|---|---|"]
    for (env, split, config), recs in group_by_variant(records).items():
        by = defaultdict(list)
        for r in recs:
            by[r.get("model") or r.get("model_id") or "?"].append(bool(r["success"]))  # a folder run names its model
        lines.append(f"| {env} | {split} | {config} | "
                     + ", ".join(f"{m}: {sum(v)}/{len(v)}" for m, v in sorted(by.items())) + " |")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+", type=Path)
    ap.add_argument("--per-object", action="store_true", help="also successes per object")
    args = ap.parse_args(argv)
    try:
        records = load(args.dirs)
    except FileNotFoundError as err:
        print(f"results_table: {err}", file=sys.stderr)
        return 2
    print("\n".join(success_rows(records)))
    print()
    print("\n".join(failure_rows(records)))
    if args.per_object:
        print()
        print("\n".join(per_object_rows(records)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
