"""``az-manipulator render cabinets``: a gallery of procedural cabinets drawn from their specs
(no simulator): every part as the box that encloses it, handles in red, each target door or
drawer opened to part of its range, so the generator's variety shows at a glance.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from ..sim.objects import splits  # noqa: E402
from ..sim.objects.spec import ArticulationSpec, enclosing_half_extents, link_poses  # noqa: E402

OPEN_FRACTION = 0.6  # targets drawn this far open: a door's swing and a drawer's travel both show
HANDLE_COLOR = (0.85, 0.1, 0.1, 1.0)
# The 6 faces of a unit cube, as indices into its 8 corners (corner k has bits x, y, z).
_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
_CORNERS = np.array([[(k >> 2) & 1, (k >> 1) & 1, k & 1] for k in range(8)], float) * 2 - 1


def part_faces(spec: ArticulationSpec, q: dict[str, float]) -> list[tuple[np.ndarray, tuple]]:
    """(4 x 3 corners, RGBA) of every face of every part's enclosing box, in the world."""
    poses = link_poses(spec, q)
    faces = []
    for link in spec.links:
        for part in link.parts:
            m = poses[link.name] @ part.pose.matrix()
            corners = (m[:3, :3] @ (_CORNERS * enclosing_half_extents(part.shape)).T).T + m[:3, 3]
            color = HANDLE_COLOR if "handle" in part.name else tuple(part.color)
            faces += [(corners[list(f)], color) for f in _FACES]
    return faces


def opened(spec: ArticulationSpec, fraction: float = OPEN_FRACTION) -> dict[str, float]:
    """Joint positions with every target link ``fraction`` of the way open."""
    q = {}
    for name in spec.meta["target_links"]:
        joint = spec.joint_of(name)
        q[joint.name] = joint.lower + fraction * (joint.upper - joint.lower)
    return q


def _caption(entry, spec: ArticulationSpec) -> str:
    meta = spec.meta
    styles = sorted({meta["handle_styles"][n] for n in meta["target_links"]})
    ranges = sorted({round(spec.joint_of(n).upper, 2) for n in meta["target_links"]})
    unit, k = ("rad", 1.0) if entry.kind == "door" else ("cm", 100.0)
    span = "-".join(f"{r * k:.{2 if k == 1 else 0}f}" for r in (ranges[0], ranges[-1])[:len(ranges)]) + f" {unit}"
    return f"{entry.model_id}  {meta.get('layout', 'cabinet')}\n{', '.join(styles)}; range {span}"


def gallery(out: Path, split: str = "test", kinds=("drawer", "door"), per_kind: int = 5) -> Path:
    """One row per kind of the split's first ``per_kind`` models, targets opened."""
    fig = plt.figure(figsize=(3.2 * per_kind, 3.4 * len(kinds)))
    for row, kind in enumerate(kinds):
        for col, entry in enumerate(splits.cabinet_models(kind, split)[:per_kind]):
            spec = splits.generate(entry)
            ax = fig.add_subplot(len(kinds), per_kind, row * per_kind + col + 1, projection="3d")
            faces = part_faces(spec, opened(spec))
            ax.add_collection3d(Poly3DCollection([f for f, _ in faces], facecolors=[c for _, c in faces],
                                                 edgecolors=(0, 0, 0, 0.15), linewidths=0.3))
            pts = np.concatenate([f for f, _ in faces])
            lo, hi = pts.min(0), pts.max(0)
            half = (hi - lo).max() / 2
            mid = (lo + hi) / 2
            ax.set(xlim=(mid[0] - half, mid[0] + half), ylim=(mid[1] - half, mid[1] + half), zlim=(0, 2 * half))
            ax.view_init(elev=20, azim=-150)  # from the robot's side (the fronts face -x), a little left
            ax.set_axis_off()
            ax.set_title(_caption(entry, spec), fontsize=8)
    fig.suptitle(f"procedural cabinets, {split} split: targets {OPEN_FRACTION:.0%} open, handles red", fontsize=10)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
