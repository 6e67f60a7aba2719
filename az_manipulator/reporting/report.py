"""``az-manipulator report OUT_DIR [OUT_DIR ...]``: a self-contained HTML page (plus the PNGs
and videos it embeds) from one evaluation folder, or several side by side.

Per task and split: success table with 95 % intervals; success per object; failure reasons by
behavior-tree node; act() latency; a few episode videos (successes and every kind of
failure, where the run recorded videos); the policies' behavior trees.
"""
from __future__ import annotations

import argparse
import html
import shutil
import sys
from collections import defaultdict
from pathlib import Path

from ..evaluation.metrics import failure_reason, task_summary
from ..evaluation.results import EpisodeLog
from . import charts

MAX_SUCCESS_VIDEOS = 2


def load_runs(folders: list[Path]) -> dict[str, list[dict]]:
    """Records per run; a run is a folder, split further by policy config when it holds several."""
    runs: dict[str, list[dict]] = {}
    for folder in folders:
        records = EpisodeLog(folder).read()
        if not records:
            raise ValueError(f"no episodes in {folder} (expected {folder / 'episodes.jsonl'})")
        by_config = defaultdict(list)
        for r in records:
            r["_folder"] = str(folder)
            by_config[r.get("config") or "default"].append(r)
        for config, recs in by_config.items():
            name = folder.name if len(by_config) == 1 else f"{folder.name}:{config}"
            if name in runs:
                name = f"{folder.parent.name}/{name}"
            runs[name] = recs
    return runs


def _cell(summary: dict) -> str:
    lo, hi = summary["ci95"]
    text = f"{summary['success_rate']:.3f} [{lo:.2f}, {hi:.2f}] (n={summary['episodes']})"
    if summary["placeholder"]:
        text += " PLACEHOLDER, not our result"
    return html.escape(text)


def success_table(runs: dict[str, list[dict]]) -> str:
    keys = sorted({(r["env"], r["split"]) for recs in runs.values() for r in recs})
    head = "".join(f"<th>{html.escape(n)}</th>" for n in runs)
    rows = []
    for env, split in keys:
        cells = []
        for recs in runs.values():
            sub = [r for r in recs if r["env"] == env and r["split"] == split]
            cells.append(f"<td>{_cell(task_summary(sub))}</td>" if sub else "<td>-</td>")
        rows.append(f"<tr><td>{html.escape(env)}</td><td>{split}</td>{''.join(cells)}</tr>")
    return (f"<table><tr><th>task</th><th>split</th>{head}</tr>{''.join(rows)}</table>"
            "<p class=note>success rate [95 % Wilson interval] (episodes)</p>")


def pick_videos(records: list[dict]) -> list[tuple[str, dict]]:
    """A few successes and one episode of every kind of failure, among those with a video."""
    with_video = [r for r in records if r.get("video")]
    picked, kinds = [], set()
    for r in with_video:
        if r["success"] and sum(1 for label, _ in picked if label == "success") < MAX_SUCCESS_VIDEOS:
            picked.append(("success", r))
    for r in with_video:
        reason = failure_reason(r)
        if reason and charts.short_reason(reason) not in kinds:
            kinds.add(charts.short_reason(reason))
            picked.append((reason, r))
    return picked


def _video_path(record: dict) -> Path:
    p = Path(record["video"])
    return p if p.is_absolute() else Path(record["_folder"]) / p


def videos_section(runs, env, out: Path) -> str:
    items = []
    for name, recs in runs.items():
        for label, r in pick_videos([x for x in recs if x["env"] == env]):
            src = _video_path(r)
            if not src.exists():
                continue
            dst = out / "videos" / f"{name.replace('/', '_').replace(':', '_')}_{src.name}"
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)
            cap = f"{name}: {r['split']} level {r['level']} ({r.get('model_id')}): {label}"
            items.append(f"<figure><video controls muted preload=metadata width=384 src='{dst.relative_to(out)}'>"
                         f"</video><figcaption>{html.escape(cap)}</figcaption></figure>")
    return "<div class=row>" + "".join(items) + "</div>" if items else "<p class=note>no videos recorded " \
        "(run the evaluation with --record-video)</p>"


def tree_pictures(envs: list[str], out: Path) -> str:
    """Render the behavior tree of each task's policy, where the policy has one."""
    try:
        import user_solution
        from ..behavior.render import render_tree
    except ImportError as err:
        return f"<p class=note>behavior trees unavailable: {html.escape(str(err))}</p>"
    items = []
    for env in envs:
        try:
            impl = user_solution.UserPolicy(env)._impl
        except Exception as err:  # a broken policy must not break the report
            items.append(f"<p class=note>{html.escape(env)}: policy did not build ({html.escape(repr(err))})</p>")
            continue
        runner = getattr(impl, "runner", None)
        if runner is None:
            items.append(f"<p class=note>{html.escape(env)}: {type(impl).__name__} has no behavior tree</p>")
            continue
        path = out / f"tree_{env}.png"
        render_tree(runner.root, path)
        items.append(f"<figure><img src='{path.name}' alt='behavior tree of {env}'>"
                     f"<figcaption>{html.escape(env)}: {type(impl).__name__}</figcaption></figure>")
    return "".join(items)


STYLE = """body{font-family:sans-serif;margin:2em;max-width:1300px}table{border-collapse:collapse}
td,th{border:1px solid #bbb;padding:4px 8px;font-size:13px}th{background:#eee}.note{color:#666;font-size:12px}
img{max-width:100%}.row{display:flex;flex-wrap:wrap;gap:12px}figure{margin:0}figcaption{font-size:12px}"""


def build_report(folders: list[Path], out: Path, title: str | None = None) -> Path:
    runs = load_runs(folders)
    out.mkdir(parents=True, exist_ok=True)
    envs = sorted({r["env"] for recs in runs.values() for r in recs})
    parts = [f"<h1>{html.escape(title or 'Evaluation report')}</h1>",
             "<p>runs: " + ", ".join(html.escape(f"{n} ({len(r)} episodes)") for n, r in runs.items()) + "</p>",
             "<h2>Success</h2>", success_table(runs)]
    lat = charts.latency_histogram(runs, out / "latency.png")
    for env in envs:
        parts.append(f"<h2>{html.escape(env)}</h2>")
        for split in sorted({r["split"] for recs in runs.values() for r in recs if r["env"] == env}):
            png = charts.success_per_object(runs, env, split, out / f"objects_{env}_{split}.png")
            parts.append(f"<img src='{png.name}' alt='success per object, {env} {split}'>")
        png = charts.failure_reasons(runs, env, out / f"failures_{env}.png")
        parts.append(f"<img src='{png.name}' alt='failure reasons {env}'>" if png else
                     "<p class=note>no failed episodes</p>")
        parts.append("<h3>Episodes</h3>" + videos_section(runs, env, out))
    parts.append("<h2>act() latency</h2>")
    parts.append(f"<img src='{lat.name}' alt='latency histogram'>" if lat else "<p class=note>no latency recorded</p>")
    parts.append("<h2>Behavior trees</h2>" + tree_pictures(envs, out))
    page = (f"<!doctype html><html><head><meta charset=utf-8><title>{html.escape(title or 'report')}</title>"
            f"<style>{STYLE}</style></head><body>{''.join(parts)}</body></html>")
    index = out / "index.html"
    index.write_text(page)
    return index


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="az-manipulator report", description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", type=Path, help="evaluation output folder(s) (with episodes.jsonl)")
    p.add_argument("--out", type=Path, default=None, help="report folder (default: FOLDER/report for one folder)")
    p.add_argument("--title", default=None)
    args = p.parse_args(argv)
    for f in args.folders:
        if not (f / "episodes.jsonl").exists():
            print(f"az-manipulator report: {f} has no episodes.jsonl (not an evaluation output folder)", file=sys.stderr)
            return 2
    if args.out is None and len(args.folders) > 1:
        print("az-manipulator report: give --out when comparing several folders", file=sys.stderr)
        return 2
    out = args.out or args.folders[0] / "report"
    index = build_report(args.folders, out, args.title)
    print(f"report: {index}")
    return 0
