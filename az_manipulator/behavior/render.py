"""Draw a behavior tree to PNG / SVG: graphviz when its ``dot`` binary exists, matplotlib otherwise."""
from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import py_trees
from py_trees.common import Status

from az_manipulator.behavior.behaviours import ConditionBehaviour
from az_manipulator.behavior.runner import root_of

STATUS_COLOURS = {Status.SUCCESS: "#2e7d32", Status.FAILURE: "#c62828", Status.RUNNING: "#1565c0",
                  Status.INVALID: "#9e9e9e"}


def kind_of(node: py_trees.behaviour.Behaviour) -> tuple[str, str]:
    """(tag, fill colour) by node type, after py_trees' usual glyphs."""
    if isinstance(node, py_trees.composites.Sequence):
        return "->", "#fff3e0"
    if isinstance(node, py_trees.composites.Selector):
        return "?", "#e0f7fa"
    if isinstance(node, py_trees.composites.Parallel):
        return "||", "#f3e5f5"
    if isinstance(node, py_trees.decorators.Decorator):
        return "deco", "#fffde7"
    if isinstance(node, ConditionBehaviour):
        return "cond", "#e8f5e9"
    return "", "#eeeeee"


def render_tree(tree, path: str | Path, use_dot: bool | None = None) -> Path:
    """Write a drawing of ``tree`` to ``path`` (format from its suffix: .png, .svg; .dot with graphviz).

    ``use_dot``: None picks graphviz if ``dot`` is on PATH; False forces the matplotlib drawing.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    root = root_of(tree)
    fmt = path.suffix.lstrip(".").lower() or "png"
    if use_dot is None:
        use_dot = shutil.which("dot") is not None
    if use_dot:
        graph = py_trees.display.dot_tree(root)
        graph.write(str(path), format="raw" if fmt == "dot" else fmt)
    else:
        if fmt not in ("png", "svg", "pdf"):
            raise ValueError(f"without graphviz only png, svg or pdf can be drawn, not {fmt!r}")
        _draw_matplotlib(root, path, fmt)
    return path


def _layout(root) -> tuple[dict, int, int]:
    """Leaves side by side in order; a parent centred over its children. Returns ({node: (x, depth)},
    number of leaves, depth)."""
    pos, next_x, max_depth = {}, [0], [0]

    def place(node, depth):
        max_depth[0] = max(max_depth[0], depth)
        if not node.children:
            pos[node] = (next_x[0], depth)
            next_x[0] += 1
            return
        for child in node.children:
            place(child, depth + 1)
        xs = [pos[c][0] for c in node.children]
        pos[node] = ((xs[0] + xs[-1]) / 2.0, depth)

    place(root, 0)
    return pos, next_x[0], max_depth[0]


def _draw_matplotlib(root, path: Path, fmt: str) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure  # no pyplot: no global figure state, no display needed
    from matplotlib.patches import Patch

    pos, n_leaves, depth = _layout(root)
    width, height = max(4.0, 1.9 * n_leaves), max(2.5, 1.3 * (depth + 1) + 0.6)
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(-0.6, max(n_leaves - 1, 0) + 0.6)
    ax.set_ylim(-depth - 0.6, 0.6)
    ax.axis("off")
    for node, (x, d) in pos.items():
        for child in node.children:
            cx, cd = pos[child]
            ax.plot([x, cx], [-d - 0.18, -cd + 0.18], color="#616161", lw=1.0, zorder=1)
    for node, (x, d) in pos.items():
        tag, fill = kind_of(node)
        label = "\n".join(textwrap.wrap(node.name, 16)) or "?"
        if tag:
            label = f"[{tag}] {label}"
        ax.text(x, -d, label, ha="center", va="center", fontsize=8, zorder=2,
                bbox=dict(boxstyle="round,pad=0.35", fc=fill, ec=STATUS_COLOURS.get(node.status, "#9e9e9e"),
                          lw=2.0))
    handles = [Patch(fc="white", ec=c, lw=2, label=s.value) for s, c in STATUS_COLOURS.items()]
    ax.legend(handles=handles, loc="lower right", fontsize=7, frameon=False)
    fig.savefig(str(path), format=fmt, dpi=100)
