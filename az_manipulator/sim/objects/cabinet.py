"""Procedural cabinets for OpenCabinetDrawer / OpenCabinetDoor.

The cabinet stands with its bottom at z = 0, its body centred on x = y = 0 and its front facing
-x (towards the robot). Everything is built from boxes, cylinders and spheres, each one convex
collision piece, so drawers slide in real bays and handles can be grasped from behind.

Size follows PartNet-Mobility: the body's bounding-box diagonal is 2.0 in the normalised model
and the dataset's per-model ``scale`` multiplies it (ManiSkill's ``info_cabinet_*_train.json``
scales lie in 0.28-0.81, so diagonals of 0.56-1.62 m). Details that a real cabinet has in
absolute units (panel thickness, clearances, handles) are drawn in metres.

Layout: the interior is split into rows stacked bottom to top; a row holds one drawer, one or
two doors, or is an open niche. Fronts are full-overlay: they sit a few millimetres in front of
the body with their outer edges flush with the body's sides, and door hinges lie on the body's
outer vertical edges, so a door swings past the side panel without touching it.

Doors: single doors may also be hinged at their bottom or top edge (``meta["hinge_sides"]``:
"bottom", "top"), their handle in the middle of the opposite edge.

"Left" and "right" are as seen by someone facing the cabinet's front (looking along +x):
left is +y.

Tables (drawer cabinets only, ``meta["layout"] == "table"``): the drawers hang in a case under
an overhanging top that stands on four legs, so the drawers sit high with the top's edge above
their handles and nothing but legs below them.

The ranges follow what real models have and earlier versions lacked (``scripts/object_stats.py``
measured the gap): door ranges up to pi, bars and knobs that stand only a few millimetres off the front,
small knobs, door handles right at the free edge, low cabinets, and bars on a mount plate nearly
flush with the front that runs past the bar (``meta["mounted_handles"]``; a refrigerator's grip).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .spec import (ArticulationSpec, Box, Cylinder, JointSpec, LinkSpec, Part, Pose, Sphere,
                   enclosing_half_extents, quat_about)

KINDS = ("drawer", "door")
HANDLE_STYLES = ("horizontal_bar", "vertical_bar", "knob", "edge_pull")
MAX_TARGET_LINKS = 6
MIN_SCALE, MAX_SCALE = 0.25, 2.0  # the dataset's scales lie in 0.28-0.81

# Reachability: the mobile Panda's hand works up to about 1.4 m; keep the body a bit lower.
MAX_HEIGHT = 1.3
MAX_DEPTH = 0.62
# A door opens to U(lo, hi) rad: real cupboards stop at 90 degrees, refrigerators and safes near 180.
DOOR_RANGE_RAD = (np.pi / 2, np.pi)
# A door alone in its row (where it can be: see _flap_side) is hinged at its bottom edge (a drop-front,
# an oven's door) or its top
# edge (a flap-up) this often; the rest at a side. Drawn from a stream of their own, so every other
# part of every cabinet stays as it was.
FLAP_PROBABILITY = {"bottom": 0.3, "top": 0.2}
# A bottom-hinged door stops lying flat (or just short of it); a top-hinged one (only on the top
# row: it rises above its hinge) stops 0.2-0.5 rad past level. It has no stay: its centre of mass
# stays on the robot's side of the hinge, so let go it falls shut (the joint's friction, 0.05-0.15
# N m, holds none of its weight) and a robot must hold it up. Their hinge line is on the door's
# front face, so the panel never turns into the body or below its hinge.
FLAP_RANGE_RAD = {"bottom": (np.pi / 2 - 0.1, np.pi / 2), "top": (1.75, 2.1)}
FLAP_STREAM = 1  # the hinge stream's seed is (cabinet seed, this)
# A bar on a mount plate (a refrigerator's grip, a furniture pull on a back plate): the plate lies
# nearly flush with the front (standing MOUNT_PROUD_M off it), runs MOUNT_EXTRA_M farther than the
# bar's posts in all (shared between its two ends), and is MOUNT_WIDTH_RATIO of the bar's thickness
# wide. The plate is part of the handle, as on real models, so a handle mask holds grip and plate.
# Drawn from a stream of its own for every moving link, so every other part stays as it was.
MOUNT_PROBABILITY = 0.2
MOUNT_PROUD_M = (0.002, 0.008)  # the real refrigerator's strip: 4 mm
MOUNT_EXTRA_M = (0.04, 0.35)  # the real refrigerator's: a 46 cm strip under a 16 cm grip
MOUNT_WIDTH_RATIO = (1.3, 2.5)
MOUNT_EDGE_MARGIN_M = 0.003  # the plate stops this short of the front's edges
MOUNT_STREAM = 2
# A bottom hinge at least this high: the opened door lies face down, its handle (standing up to
# 7.5 cm off the front) under it, above the floor.
FLAP_MIN_BOTTOM_HINGE_M = 0.1
# Clear space behind a bar or knob: half the handles stand close to the front as most real ones
# do (a finger's width or less), half leave a full finger's room.
LOW_STANDOFF_M, HIGH_STANDOFF_M = (0.006, 0.02), (0.02, 0.05)
# How far an edge pull's lip stands out. The real standoffs measured are bars'; lips standing out
# 6-20 mm were tried and every door failure then was one (a pinch on a few mm of plate: see
# docs/results), so lips keep the range they had until a policy can hook a door's edge.
LIP_OUT_M = (0.025, 0.05)
# Smallest useful interior height of a row, metres.
MIN_ROW_HEIGHT = {"drawer": 0.075, "doors": 0.16, "open": 0.10}

Color = tuple[float, float, float, float]
BODY_COLORS: tuple[tuple[float, float, float], ...] = (
    (0.56, 0.38, 0.22),  # walnut
    (0.76, 0.60, 0.42),  # oak
    (0.86, 0.74, 0.56),  # birch
    (0.92, 0.92, 0.89),  # white laminate
    (0.55, 0.56, 0.58),  # grey
    (0.22, 0.20, 0.19),  # dark stain
    (0.45, 0.55, 0.62),  # blue-grey paint
    (0.62, 0.68, 0.55),  # sage paint
)
METAL_COLORS: tuple[tuple[float, float, float], ...] = (
    (0.80, 0.80, 0.83),  # brushed steel
    (0.90, 0.91, 0.93),  # chrome
    (0.72, 0.56, 0.26),  # brass
    (0.42, 0.30, 0.20),  # bronze
    (0.08, 0.08, 0.09),  # black metal
)


# --------------------------------------------------------------------------------------------
# Small geometry helpers
# --------------------------------------------------------------------------------------------
def _box(name: str, lo, hi, color: Color) -> Part:
    """Axis-aligned box between corners ``lo`` and ``hi`` (link frame)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    centre = tuple(float(v) for v in (lo + hi) / 2)
    half = tuple(float(v) for v in (hi - lo) / 2)
    return Part(name, Box(half), Pose(centre), color)


# Rotations taking a cylinder's local x axis onto the named axis.
_ROD_ROTATION = {
    "x": (1.0, 0.0, 0.0, 0.0),
    "y": quat_about((0, 0, 1), np.pi / 2),
    "z": quat_about((0, 1, 0), -np.pi / 2),
}


def _rod(name: str, centre, axis: str, radius: float, length: float, color: Color) -> Part:
    """Cylinder of ``length`` along the link axis ``axis`` ('x', 'y' or 'z')."""
    p = tuple(float(v) for v in centre)
    return Part(name, Cylinder(float(radius), float(length) / 2), Pose(p, _ROD_ROTATION[axis]), color)


def _jitter(rgb, rng: np.random.Generator, amount: float = 0.04) -> Color:
    c = np.clip(np.asarray(rgb) + rng.uniform(-amount, amount, 3), 0.0, 1.0)
    return (float(c[0]), float(c[1]), float(c[2]), 1.0)


def _luminance(c) -> float:
    return 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]


# --------------------------------------------------------------------------------------------
# Random choices that stay fixed for one cabinet
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Table:
    """Top and legs of a table-style cabinet."""

    overhang: float  # the top reaches this far past the case, front, back and sides
    top_t: float  # thickness of the top
    leg: float  # side of the square legs


@dataclass(frozen=True)
class _Style:
    panel_t: float  # body panels
    front_t: float  # drawer fronts and door panels
    wall_t: float  # drawer box walls
    gap: float  # fronts stand this far in front of the body's front face
    reveal: float  # half the gap between neighbouring fronts
    clearance: float  # drawer box to bay, every side
    plinth: float  # height of the recessed kick board (0: sides stand on the floor); a table's leg room
    body_color: Color
    front_color: Color
    handle_color: Color
    top_t: float = 0.0  # thickness of the top panel (0: panel_t); a table's top is thicker
    table: _Table | None = None

    @property
    def top_thickness(self) -> float:
        return self.top_t or self.panel_t


def _sample_style(rng: np.random.Generator) -> _Style:
    body_rgb = BODY_COLORS[rng.integers(len(BODY_COLORS))]
    front_rgb = body_rgb if rng.random() < 0.5 else BODY_COLORS[rng.integers(len(BODY_COLORS))]
    return _Style(
        panel_t=float(rng.uniform(0.015, 0.025)),
        front_t=float(rng.uniform(0.015, 0.025)),
        wall_t=float(rng.uniform(0.008, 0.012)),
        gap=float(rng.uniform(0.003, 0.005)),
        reveal=float(rng.uniform(0.0015, 0.0025)),
        clearance=float(rng.uniform(0.003, 0.005)),
        plinth=float(rng.uniform(0.03, 0.08)) if rng.random() < 0.6 else 0.0,
        body_color=_jitter(body_rgb, rng),
        front_color=_jitter(front_rgb, rng),
        handle_color=_contrasting_metal(rng, front_rgb),
    )


def _contrasting_metal(rng: np.random.Generator, background) -> Color:
    """A metal colour that stands out against the fronts (so the handle is visible)."""
    for i in rng.permutation(len(METAL_COLORS)):
        if abs(_luminance(METAL_COLORS[i]) - _luminance(background)) >= 0.25:
            return _jitter(METAL_COLORS[i], rng, 0.02)
    most_different = max(METAL_COLORS, key=lambda c: abs(_luminance(c) - _luminance(background)))
    return _jitter(most_different, rng, 0.02)


@dataclass
class _Row:
    """One horizontal band of the interior; ``z0``/``z1`` bound the bay between panels."""

    content: str  # "drawer", "doors" or "open"
    n_doors: int = 0
    target: bool = False
    weight: float = 1.0
    z0: float = 0.0
    z1: float = 0.0
    front_z0: float = 0.0  # outer z range that the overlay fronts cover
    front_z1: float = 0.0

    @property
    def min_height(self) -> float:
        return MIN_ROW_HEIGHT[self.content]


@dataclass
class _Dims:
    width: float  # y
    depth: float  # x
    height: float  # z

    @property
    def front_x(self) -> float:
        return -self.depth / 2


# --------------------------------------------------------------------------------------------
# Public entry point
# --------------------------------------------------------------------------------------------
def generate_cabinet(seed: int, kind: str, scale: float, num_target_links: int) -> ArticulationSpec:
    """A cabinet whose ``num_target_links`` drawers (``kind="drawer"``) or doors
    (``kind="door"``) are task targets, each with a handle. Deterministic in its arguments."""
    _check_args(kind, scale, num_target_links)
    rng = np.random.default_rng(seed)
    style = _sample_style(rng)
    rows = _plan_required_rows(rng, kind, num_target_links)
    outer = _sample_size(rng, scale, _min_body_height(rows, style))
    dims, style = _as_table(rng, kind, rows, outer, style)
    if style.table is None:
        rows = _add_optional_rows(rng, kind, rows, dims, style)
    _place_rows(rows, dims, style)

    body = LinkSpec("body", _body_parts(rng, rows, dims, style))
    spec = ArticulationSpec(name=f"cabinet_{kind}_{seed}", links=[body], joints=[], density=500.0, friction=1.0)
    flaps = np.random.default_rng([seed, FLAP_STREAM]) if kind == "door" else None
    handle_styles, hinge_sides, targets = _add_moving_links(rng, spec, rows, dims, style, flaps)
    mounted = _mount_bars(np.random.default_rng([seed, MOUNT_STREAM]), spec, handle_styles)

    target_joints = [spec.joint_of(name).name for name in targets]
    spec.meta = {
        "category": "cabinet",
        "kind": kind,
        "scale": float(scale),
        "seed": int(seed),
        "target_links": targets,
        "target_joints": target_joints,
        "handle_styles": handle_styles,
        "hinge_sides": hinge_sides,
        "mounted_handles": mounted,
        "size_xyz": [outer.depth, outer.width, outer.height],
        "layout": "table" if style.table is not None else "cabinet",
        "rows": [r.content if r.content != "doors" else f"doors{r.n_doors}" for r in rows],
        "frame": "front faces -x, bottom at z=0, body centred on x=y=0; left = +y",
    }
    spec.validate()
    return spec


def _check_args(kind: str, scale: float, num_target_links: int) -> None:
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    # Below ~0.25 (a 0.5 m diagonal) drawer boxes and handles no longer fit their fronts.
    if not MIN_SCALE <= scale <= MAX_SCALE:
        raise ValueError(f"scale {scale} is outside the supported range [{MIN_SCALE}, {MAX_SCALE}]")
    if not 1 <= num_target_links <= MAX_TARGET_LINKS:
        raise ValueError(f"num_target_links must be in 1..{MAX_TARGET_LINKS}, got {num_target_links}")


# --------------------------------------------------------------------------------------------
# Layout: rows and outer size
# --------------------------------------------------------------------------------------------
def _plan_required_rows(rng: np.random.Generator, kind: str, n_targets: int) -> list[_Row]:
    """Rows that carry the target links, bottom to top."""
    if kind == "drawer":
        return [_Row("drawer", target=True, weight=float(rng.uniform(0.8, 1.3))) for _ in range(n_targets)]
    # Doors come in pairs (left- and right-hinged) where possible; two single doors stacked
    # is the other common two-door layout.
    if n_targets == 2 and rng.random() < 0.25:
        per_row = [1, 1]
    else:
        per_row = [2] * (n_targets // 2) + [1] * (n_targets % 2)
        rng.shuffle(per_row)
    return [_Row("doors", n_doors=n, target=True, weight=float(rng.uniform(2.5, 3.5))) for n in per_row]


def _min_body_height(rows: list[_Row], style: _Style) -> float:
    panels = len(rows) * style.panel_t + style.top_thickness
    return style.plinth + panels + sum(r.min_height for r in rows) + 0.02


def _sample_size(rng: np.random.Generator, scale: float, min_height: float) -> _Dims:
    """Outer size with bounding-box diagonal 2 * scale and plausible proportions."""
    diag = 2.0 * scale
    # Real cabinets are 0.35-0.6 m deep and 0.4 m or more tall; small scales cannot reach that,
    # so the floors shrink with the diagonal.
    min_depth = min(0.35, 0.38 * diag)
    min_height = max(min_height, min(0.4, 0.45 * diag))
    for _ in range(200):
        # Heights from 0.45 of the width-ish ratio: low chests and sideboards put drawers near the floor.
        ratios = np.array([rng.uniform(0.6, 1.4), rng.uniform(0.45, 0.8), rng.uniform(0.45, 1.6)])
        width, depth, height = ratios / np.linalg.norm(ratios) * diag
        if (min_height <= height <= MAX_HEIGHT and min_depth <= depth <= MAX_DEPTH
                and depth <= 1.2 * width and width >= 0.3 * diag):
            return _Dims(float(width), float(depth), float(height))
    # No plausible draw (an extreme scale): pin the height and share the rest of the diagonal.
    height = float(np.clip(min_height, 0.3 * diag, min(MAX_HEIGHT, 0.95 * diag)))
    rest = np.sqrt(max(diag**2 - height**2, 1e-4))
    depth = float(min(0.55 * rest, MAX_DEPTH))
    width = float(np.sqrt(max(rest**2 - depth**2, 1e-4)))
    return _Dims(width, depth, height)


# Tables: how often a drawer cabinet is one, and the least leg room that makes it one.
TABLE_PROBABILITY = 0.25
MIN_LEG_ROOM = 0.25
TABLE_ROW_HEIGHT = (0.09, 0.16)  # interior height of a drawer in a table's case


def _as_table(rng: np.random.Generator, kind: str, rows: list[_Row], outer: _Dims,
              style: _Style) -> tuple[_Dims, _Style]:
    """Turn a drawer cabinet of outer size ``outer`` into a table (a case of drawers under an
    overhanging top, on legs) with probability TABLE_PROBABILITY, when there is leg room.
    Returns the case's size and the style; the top's overhang keeps the outer size."""
    if kind != "drawer" or rng.random() >= TABLE_PROBABILITY:
        return outer, style
    table = _Table(overhang=float(rng.uniform(0.015, 0.05)), top_t=float(rng.uniform(0.025, 0.04)),
                   leg=float(rng.uniform(0.035, 0.06)))
    interior = sum(float(rng.uniform(*TABLE_ROW_HEIGHT)) for _ in rows)
    leg_room = outer.height - table.top_t - len(rows) * style.panel_t - interior
    case = _Dims(outer.width - 2 * table.overhang, outer.depth - 2 * table.overhang, outer.height)
    if leg_room < MIN_LEG_ROOM or case.depth < 0.25 or case.width < 0.3:
        return outer, style
    return case, replace(style, plinth=float(leg_room), top_t=table.top_t, table=table)


def _table_top_and_legs(dims: _Dims, style: _Style) -> list[Part]:
    """The top slab over the case (reaching ``overhang`` past it) and four legs under it."""
    table, c = style.table, style.body_color
    w2, d2, h = dims.width / 2, dims.depth / 2, dims.height
    o, s = table.overhang, table.leg
    parts = [_box("table_top", (-d2 - o, -w2 - o, h - table.top_t), (d2 + o, w2 + o, h), c)]
    for i, (x, y) in enumerate(((-d2, -w2), (-d2, w2 - s), (d2 - s, -w2), (d2 - s, w2 - s))):
        parts.append(_box(f"leg_{i}", (x, y, 0.0), (x + s, y + s, style.plinth), c))
    return parts


def _free_height(rows: list[_Row], dims: _Dims, style: _Style) -> float:
    return dims.height - _min_body_height(rows, style)


def _add_optional_rows(rng: np.random.Generator, kind: str, rows: list[_Row], dims: _Dims,
                       style: _Style) -> list[_Row]:
    """Non-target rows that make cabinets look less alike, added only where height allows."""
    rows = list(rows)

    def fits(row: _Row) -> bool:
        return _free_height(rows, dims, style) >= row.min_height + style.panel_t + 0.05

    if kind == "drawer":
        doors = _Row("doors", n_doors=int(rng.integers(1, 3)), weight=float(rng.uniform(2.0, 3.0)))
        if rng.random() < 0.3 and fits(doors):
            rows.insert(0, doors)  # a cupboard under the drawers
    else:
        for _ in range(int(rng.integers(1, 3))):
            drawer = _Row("drawer", weight=float(rng.uniform(0.8, 1.2)))
            if rng.random() < 0.35 and fits(drawer):
                rows.append(drawer)  # drawers over the cupboard, as in a sideboard
    niche = _Row("open", weight=float(rng.uniform(0.8, 1.5)))
    if rng.random() < 0.15 and fits(niche):
        rows.insert(int(rng.integers(0, 2)) * len(rows), niche)
    return rows


def _place_rows(rows: list[_Row], dims: _Dims, style: _Style) -> None:
    """Set each row's bay (``z0``, ``z1``) and the z range its fronts cover."""
    t = style.panel_t
    bottom, top = style.plinth + t, dims.height - style.top_thickness
    available = top - bottom - (len(rows) - 1) * t
    minimum = sum(r.min_height for r in rows)
    weights = np.array([r.weight for r in rows])
    if available >= minimum:
        heights = [r.min_height for r in rows] + (available - minimum) * weights / weights.sum()
    else:  # too small for the minimums: shrink everything alike rather than fail
        heights = available * np.array([r.min_height for r in rows]) / minimum
    z = bottom
    for i, (row, h) in enumerate(zip(rows, heights)):
        row.z0, row.z1 = float(z), float(z + h)
        # Overlay fronts reach the middle of the shelf between rows, or the outer edges.
        lower_edge = style.plinth if i == 0 else row.z0 - t / 2
        # Under a table's overhanging top the highest front stops at the top's underside.
        top_edge = dims.height if style.table is None else top
        upper_edge = top_edge if i == len(rows) - 1 else row.z1 + t / 2
        row.front_z0, row.front_z1 = float(lower_edge + style.reveal), float(upper_edge - style.reveal)
        z += h + t


# --------------------------------------------------------------------------------------------
# Body (root link)
# --------------------------------------------------------------------------------------------
def _body_parts(rng: np.random.Generator, rows: list[_Row], dims: _Dims, style: _Style) -> list[Part]:
    t, c = style.panel_t, style.body_color
    w2, d2, h = dims.width / 2, dims.depth / 2, dims.height
    inner_y = w2 - t
    back_x = d2 - t  # front face of the back panel
    top_t = style.top_thickness
    # A table's case hangs above its legs and under its top; a cabinet's sides run floor to top.
    sides_z0, sides_z1 = (0.0, h) if style.table is None else (style.plinth, h - top_t)
    parts = [
        _box("frame_left", (-d2, w2 - t, sides_z0), (d2, w2, sides_z1), c),
        _box("frame_right", (-d2, -w2, sides_z0), (d2, -w2 + t, sides_z1), c),
        _box("frame_bottom", (-d2, -inner_y, style.plinth), (back_x, inner_y, style.plinth + t), c),
        _box("frame_back", (back_x, -inner_y, style.plinth), (d2, inner_y, h - top_t), c),
    ]
    if style.table is None:
        parts.insert(2, _box("frame_top", (-d2, -inner_y, h - t), (back_x, inner_y, h), c))
    else:
        parts += _table_top_and_legs(dims, style)
    if style.plinth > 0 and style.table is None:
        recess = float(rng.uniform(0.02, 0.05))
        parts.append(_box("frame_plinth", (-d2 + recess, -inner_y, 0),
                          (-d2 + recess + t, inner_y, style.plinth), c))
    for i, row in enumerate(rows[:-1]):
        parts.append(_box(f"shelf_{i}", (-d2, -inner_y, row.z1), (back_x, inner_y, row.z1 + t), c))
    parts += _door_bay_interior(rng, rows, dims, style)
    return parts


def _door_bay_interior(rng: np.random.Generator, rows: list[_Row], dims: _Dims, style: _Style) -> list[Part]:
    """Shelves and a middle divider inside cupboard rows, set back from the front edge."""
    t, c = style.panel_t, style.body_color
    inner_y, back_x = dims.width / 2 - t, dims.depth / 2 - t
    setback = float(rng.uniform(0.01, 0.03))
    x0 = -dims.depth / 2 + setback
    parts: list[Part] = []
    for i, row in enumerate(rows):
        if row.content not in ("doors", "open"):
            continue
        if row.n_doors == 2 and rng.random() < 0.6:
            parts.append(_box(f"divider_{i}", (x0, -t / 2, row.z0), (back_x, t / 2, row.z1), c))
        n_shelves = int((row.z1 - row.z0) // 0.3)
        for k in range(n_shelves):
            z = row.z0 + (k + 1) * (row.z1 - row.z0) / (n_shelves + 1) - t / 2
            parts.append(_box(f"shelf_inner_{i}_{k}", (x0, -inner_y, z), (back_x, inner_y, z + t), c))
    return parts


# --------------------------------------------------------------------------------------------
# Moving links
# --------------------------------------------------------------------------------------------
def _add_moving_links(rng: np.random.Generator, spec: ArticulationSpec, rows: list[_Row], dims: _Dims,
                      style: _Style, flaps: np.random.Generator | None = None) -> tuple[dict, dict, list[str]]:
    """Append drawer and door links; return handle styles, hinge sides and target link names.
    ``flaps``: the stream that hinges single doors at their bottom or top edge (none: never)."""
    handle_styles: dict[str, str] = {}
    hinge_sides: dict[str, str] = {}
    targets: list[str] = []
    n_drawers = n_doors = 0
    for row in rows:
        if row.content == "drawer":
            name = f"drawer_{n_drawers}"
            n_drawers += 1
            link, joint, handle = _drawer(rng, name, row, dims, style)
            _append(spec, link, joint, handle_styles, handle)
            if row.target:
                targets.append(name)
        elif row.content == "doors":
            for side in _hinge_sides(rng, row.n_doors):
                name = f"door_{n_doors}"
                n_doors += 1
                link, joint, handle = _door(rng, name, row, side, dims, style)
                flap = _flap_side(flaps, row, row is rows[-1]) if row.n_doors == 1 and flaps else None
                if flap is not None:  # the side door above was drawn all the same: the main stream is kept
                    side = flap
                    link, joint, handle = _flap_door(flaps, name, row, side, dims, style)
                _append(spec, link, joint, handle_styles, handle)
                hinge_sides[name] = side
                if row.target:
                    targets.append(name)
    return handle_styles, hinge_sides, targets


def _append(spec, link, joint, handle_styles, handle) -> None:
    spec.links.append(link)
    spec.joints.append(joint)
    handle_styles[link.name] = handle


def _hinge_sides(rng: np.random.Generator, n_doors: int) -> list[str]:
    if n_doors == 2:
        return ["left", "right"]
    return ["left" if rng.random() < 0.5 else "right"]


def _flap_side(flaps: np.random.Generator, row: _Row, top_row: bool) -> str | None:
    """"bottom", "top" or None (a side hinge) for a single door: a bottom hinge off the floor (an
    oven's door opens above it), a top hinge on the top row."""
    u = float(flaps.random())
    if u < FLAP_PROBABILITY["bottom"]:
        return "bottom" if row.front_z0 >= FLAP_MIN_BOTTOM_HINGE_M else None
    if u < FLAP_PROBABILITY["bottom"] + FLAP_PROBABILITY["top"]:
        return "top" if top_row else None
    return None


def _flap_door(rng: np.random.Generator, name: str, row: _Row, side: str, dims: _Dims,
               style: _Style) -> tuple[LinkSpec, JointSpec, str]:
    """An overlay door hinged at its bottom or top edge; the link frame is on the hinge line (the
    door's front face at that edge), and opening swings the free edge out towards -x (down or up)."""
    bottom = side == "bottom"
    door_h = row.front_z1 - row.front_z0
    w2 = dims.width / 2
    face_x = 0.0
    z_free = door_h if bottom else -door_h
    z0, z1 = sorted((0.0, z_free))
    panel = _box("door_panel", (face_x, -w2, z0), (style.front_t, w2, z1), style.front_color)
    handle_style, handle_parts = _flap_handle(rng, _FrontRect(face_x, -w2, w2, z0, z1), z_free, style)
    # Bottom hinge: a positive angle about -y brings the top (+z) towards -x; top hinge: about +y.
    axis = (0.0, -1.0, 0.0) if bottom else (0.0, 1.0, 0.0)
    origin = Pose((dims.front_x - style.gap - style.front_t, 0.0, row.front_z0 if bottom else row.front_z1))
    joint = JointSpec(f"joint_{name}", "revolute", "body", name, origin=origin, axis=axis,
                      lower=0.0, upper=float(rng.uniform(*FLAP_RANGE_RAD[side])))
    return LinkSpec(name, [panel] + handle_parts), joint, handle_style


def _drawer(rng: np.random.Generator, name: str, row: _Row, dims: _Dims,
            style: _Style) -> tuple[LinkSpec, JointSpec, str]:
    """An open box behind an overlay front; the link frame sits on the body's front plane at the
    bay's centre, and the joint slides it out along -x."""
    c, tw = style.clearance, style.wall_t
    zc = (row.z0 + row.z1) / 2
    half_w = dims.width / 2 - style.panel_t - c  # box outer half-width inside the bay
    bay_h = row.z1 - row.z0
    box_h = (bay_h - 2 * c) * float(rng.uniform(0.65, 0.9))
    z_lo = -bay_h / 2 + c  # box bottom, relative to the bay centre
    interior_depth = dims.depth - style.panel_t
    depth = (interior_depth - 2 * c) * float(rng.uniform(0.8, 0.97))
    x_rear_of_front = -style.gap
    col = style.front_color

    front_x0 = x_rear_of_front - style.front_t
    front = _box("drawer_front", (front_x0, -dims.width / 2, row.front_z0 - zc),
                 (x_rear_of_front, dims.width / 2, row.front_z1 - zc), col)
    box_x0, box_x1 = x_rear_of_front, depth
    parts = [
        front,
        _box("drawer_bottom", (box_x0, -half_w, z_lo), (box_x1, half_w, z_lo + tw), col),
        _box("drawer_side_left", (box_x0, half_w - tw, z_lo + tw), (box_x1, half_w, z_lo + box_h), col),
        _box("drawer_side_right", (box_x0, -half_w, z_lo + tw), (box_x1, -half_w + tw, z_lo + box_h), col),
        _box("drawer_back", (box_x1 - tw, -half_w + tw, z_lo + tw), (box_x1, half_w - tw, z_lo + box_h), col),
    ]
    front_rect = _FrontRect(face_x=front_x0, y0=-dims.width / 2, y1=dims.width / 2,
                            z0=row.front_z0 - zc, z1=row.front_z1 - zc)
    handle_style, handle_parts = _drawer_handle(rng, front_rect, style)
    link = LinkSpec(name, parts + handle_parts)
    joint = JointSpec(f"joint_{name}", "prismatic", "body", name, origin=Pose((dims.front_x, 0.0, zc)),
                      axis=(-1.0, 0.0, 0.0), lower=0.0, upper=float(rng.uniform(0.6, 0.9) * depth))
    return link, joint, handle_style


def _door(rng: np.random.Generator, name: str, row: _Row, side: str, dims: _Dims,
          style: _Style) -> tuple[LinkSpec, JointSpec, str]:
    """An overlay door; the link frame is on the hinge line (the door's rear outer edge, flush
    with the body's side), so opening swings the free edge towards -x and round the side."""
    sign = 1.0 if side == "left" else -1.0  # left hinge at +y
    hinge_y = sign * dims.width / 2
    door_w = dims.width if row.n_doors == 1 else dims.width / 2 - style.reveal
    zc = (row.front_z0 + row.front_z1) / 2
    half_h = (row.front_z1 - row.front_z0) / 2
    face_x = -style.front_t
    # Door extends from the hinge (y = 0 in the link frame) towards the cabinet's centre.
    y_free = -sign * door_w
    y0, y1 = sorted((0.0, y_free))
    panel = _box("door_panel", (face_x, y0, -half_h), (0.0, y1, half_h), style.front_color)
    front_rect = _FrontRect(face_x=face_x, y0=y0, y1=y1, z0=-half_h, z1=half_h)
    handle_style, handle_parts = _door_handle(rng, front_rect, y_free, zc, style)
    link = LinkSpec(name, [panel] + handle_parts)
    # Left hinge: positive angle about -z brings the free edge (-y side) towards -x.
    axis = (0.0, 0.0, -1.0) if side == "left" else (0.0, 0.0, 1.0)
    origin = Pose((dims.front_x - style.gap, hinge_y, zc))
    joint = JointSpec(f"joint_{name}", "revolute", "body", name, origin=origin, axis=axis,
                      lower=0.0, upper=float(rng.uniform(*DOOR_RANGE_RAD)))
    return link, joint, handle_style


# --------------------------------------------------------------------------------------------
# Handles
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _FrontRect:
    """The front face of a drawer front or door panel in its link frame (plane x = face_x)."""

    face_x: float
    y0: float
    y1: float
    z0: float
    z1: float


@dataclass(frozen=True)
class _HandleSize:
    thickness: float  # bar diameter
    standoff: float  # clear space between the front and the back of the bar
    post_radius: float
    square_bar: bool
    lip_t: float  # edge pull plate thickness
    lip_out: float  # edge pull: how far the plate stands out of the front
    knob_radius: float
    knob_is_ball: bool
    edge_margin: float = 0.03  # bar end or knob to the front's edge


def _sample_handle_size(rng: np.random.Generator) -> _HandleSize:
    thickness = float(rng.uniform(0.01, 0.025))
    standoff_range = LOW_STANDOFF_M if rng.random() < 0.5 else HIGH_STANDOFF_M
    return _HandleSize(
        thickness=thickness,
        standoff=float(rng.uniform(*standoff_range)),
        post_radius=float(min(thickness / 2, rng.uniform(0.004, 0.007))),
        square_bar=bool(rng.random() < 0.3),
        lip_t=float(rng.uniform(0.01, 0.015)),
        lip_out=float(rng.uniform(*LIP_OUT_M)),
        knob_radius=float(rng.uniform(0.008, 0.02)),
        knob_is_ball=bool(rng.random() < 0.6),
    )


def _bar_length(rng: np.random.Generator, span: float, size: _HandleSize) -> float | None:
    """Bar length 6-30 cm that fits ``span`` with margins, or None when none fits."""
    longest = min(0.30, span - 2 * size.edge_margin)
    if longest < 0.06:
        return None
    return float(rng.uniform(0.06, longest))


def _drawer_handle(rng: np.random.Generator, front: _FrontRect, style: _Style) -> tuple[str, list[Part]]:
    size = _sample_handle_size(rng)
    choice = str(rng.choice(HANDLE_STYLES, p=[0.55, 0.05, 0.22, 0.18]))
    yc = (front.y0 + front.y1) / 2
    zc = (front.z0 + front.z1) / 2
    color = style.handle_color
    if choice == "vertical_bar":
        length = _bar_length(rng, front.z1 - front.z0, size)
        if length is not None:
            return choice, _bar_handle(front.face_x, (yc, zc), "z", length, size, color)
        choice = "horizontal_bar"
    if choice == "horizontal_bar":
        length = _bar_length(rng, front.y1 - front.y0, size)
        if length is not None:
            return choice, _bar_handle(front.face_x, (yc, zc), "y", length, size, color)
        choice = "knob"
    if choice == "edge_pull":
        length = _bar_length(rng, front.y1 - front.y0, size)
        if length is not None and front.z1 - front.z0 > 0.05:
            top = front.z1 - 0.005
            lip = _box("handle_lip", (front.face_x - size.lip_out, yc - length / 2, top - size.lip_t),
                       (front.face_x + 0.001, yc + length / 2, top), color)
            return choice, [lip]
    return "knob", _knob_handle(front.face_x, (yc, zc), size, color)


def _door_handle(rng: np.random.Generator, front: _FrontRect, y_free: float, door_zc: float,
                 style: _Style) -> tuple[str, list[Part]]:
    """A handle near the door's free edge, at a height a standing robot reaches."""
    size = _sample_handle_size(rng)
    choice = str(rng.choice(HANDLE_STYLES, p=[0.12, 0.5, 0.18, 0.2]))
    inward = 1.0 if y_free < 0 else -1.0  # from the free edge towards the hinge
    height = front.z1 - front.z0
    # Near the door's middle, nudged towards ~0.9 m above the floor on tall doors, as real
    # cupboards do (``door_zc`` is the link frame's height).
    wanted = 0.9 - door_zc + float(rng.uniform(-0.05, 0.05)) * height
    zc = float(np.clip(wanted, front.z0 + 0.3 * height, front.z1 - 0.3 * height))
    span_z = 2 * min(zc - front.z0, front.z1 - zc)  # longest vertical handle centred on zc
    color = style.handle_color
    if choice == "edge_pull":
        length = _bar_length(rng, span_z, size)
        if length is not None:
            y_in = y_free + inward * float(rng.uniform(0.01, 0.02))
            ya, yb = sorted((y_in, y_in + inward * size.lip_t))
            lip = _box("handle_lip", (front.face_x - size.lip_out, ya, zc - length / 2),
                       (front.face_x + 0.001, yb, zc + length / 2), color)
            return choice, [lip]
        choice = "vertical_bar"
    # From right at the free edge (1.2 cm in) to 6 cm in.
    edge_offset = float(rng.uniform(0.012, 0.06))
    if choice == "vertical_bar":
        length = _bar_length(rng, span_z, size)
        if length is not None:
            yc = y_free + inward * (edge_offset + size.thickness / 2)
            return choice, _bar_handle(front.face_x, (yc, zc), "z", length, size, color)
        choice = "horizontal_bar"
    if choice == "horizontal_bar":
        length = _bar_length(rng, abs(y_free), size)
        if length is not None:
            yc = y_free + inward * (edge_offset + length / 2)
            return choice, _bar_handle(front.face_x, (yc, zc), "y", length, size, color)
    yc = y_free + inward * (edge_offset + size.knob_radius)
    return "knob", _knob_handle(front.face_x, (yc, zc), size, color)


def _flap_handle(rng: np.random.Generator, front: _FrontRect, z_free: float,
                 style: _Style) -> tuple[str, list[Part]]:
    """A handle in the middle of a flap door's free (top or bottom) edge: a bar along it, a lip on
    it, or a knob, within 15 % of the door's height of the edge (as on ovens and flap-ups)."""
    size = _sample_handle_size(rng)
    choice = str(rng.choice(("horizontal_bar", "edge_pull", "knob"), p=[0.6, 0.2, 0.2]))
    inward = -1.0 if z_free > 0 else 1.0  # from the free edge towards the hinge
    height, width = front.z1 - front.z0, front.y1 - front.y0
    yc = float(rng.uniform(-0.05, 0.05)) * width
    edge_offset = float(rng.uniform(0.012, max(0.015, min(0.06, 0.15 * height))))
    color = style.handle_color
    length = _bar_length(rng, width, size)
    if choice == "edge_pull" and length is not None:
        z_in = z_free + inward * float(rng.uniform(0.01, 0.02))
        za, zb = sorted((z_in, z_in + inward * size.lip_t))
        lip = _box("handle_lip", (front.face_x - size.lip_out, yc - length / 2, za),
                   (front.face_x + 0.001, yc + length / 2, zb), color)
        return choice, [lip]
    if choice != "knob" and length is not None:
        zc = z_free + inward * (edge_offset + size.thickness / 2)
        return "horizontal_bar", _bar_handle(front.face_x, (yc, zc), "y", length, size, color)
    zc = z_free + inward * (edge_offset + size.knob_radius)
    return "knob", _knob_handle(front.face_x, (yc, zc), size, color)


def _bar_handle(face_x: float, centre_yz, axis: str, length: float, size: _HandleSize,
                color: Color) -> list[Part]:
    """Two posts standing off the front and a bar across them; the gap behind the bar takes a
    finger."""
    r = size.thickness / 2
    bar_x = face_x - size.standoff - r
    yc, zc = centre_yz
    along = np.array([0.0, 1.0, 0.0]) if axis == "y" else np.array([0.0, 0.0, 1.0])
    centre = np.array([bar_x, yc, zc])
    if size.square_bar:
        half = np.array([r, r, r]) + along * (length / 2 - r)
        bar = _box("handle_bar", centre - half, centre + half, color)
    else:
        bar = _rod("handle_bar", centre, axis, r, length, color)
    post_offset = length / 2 - max(r, 0.01)
    post_len = size.standoff + r + 0.001  # reaches the bar's axis, 1 mm into the front
    posts = [
        _rod(f"handle_post_{i}", np.array([face_x - post_len / 2 + 0.001, yc, zc]) + s * post_offset * along,
             "x", size.post_radius, post_len, color)
        for i, s in enumerate((-1.0, 1.0))
    ]
    return [bar] + posts


def _knob_handle(face_x: float, centre_yz, size: _HandleSize, color: Color) -> list[Part]:
    """A thin post with a ball or disc on it; fingers close on the post behind the knob."""
    yc, zc = centre_yz
    r = size.knob_radius
    post_len = size.standoff + 0.001
    post = _rod("handle_knob_post", (face_x - post_len / 2 + 0.001, yc, zc), "x", size.post_radius, post_len, color)
    if size.knob_is_ball:
        knob = Part("handle_knob", Sphere(r), Pose((face_x - size.standoff - r, yc, zc)), color)
    else:
        disc_len = float(min(0.015, r))
        knob = _rod("handle_knob", (face_x - size.standoff - disc_len / 2, yc, zc), "x", r, disc_len, color)
    return [post, knob]


# --------------------------------------------------------------------------------------------
# Mount plates
# --------------------------------------------------------------------------------------------
BAR_STYLES = ("horizontal_bar", "vertical_bar")
FRONT_PARTS = ("drawer_front", "door_panel")


def _mount_bars(rng: np.random.Generator, spec: ArticulationSpec, handle_styles: dict[str, str]) -> list[str]:
    """Put some bars on a mount plate (MOUNT_PROBABILITY); return the links so changed. Every
    moving link draws the same numbers whether it is changed or not."""
    mounted = []
    for link in spec.links[1:]:
        draw = (rng.random(), rng.uniform(*MOUNT_PROUD_M), rng.uniform(*MOUNT_EXTRA_M), rng.random(),
                rng.uniform(*MOUNT_WIDTH_RATIO))
        if handle_styles.get(link.name) in BAR_STYLES and draw[0] < MOUNT_PROBABILITY:
            link.parts = _on_mount_plate(link.parts, *(float(v) for v in draw[1:]))
            mounted.append(link.name)
    return mounted


def _on_mount_plate(parts: list[Part], proud: float, extra: float, low_share: float,
                    width_ratio: float) -> list[Part]:
    """``parts`` with the bar and its posts moved ``proud`` off the front onto a plate that far
    proud: ``extra`` longer than the posts' span (``low_share`` of it past the lower end),
    ``width_ratio`` times the bar's thickness wide, kept inside the front's face."""
    front = next(p for p in parts if p.name in FRONT_PARTS)
    bar = next(p for p in parts if p.name == "handle_bar")
    posts = [p for p in parts if p.name.startswith("handle_post_")]
    front_half = enclosing_half_extents(front.shape)  # fronts are unrotated boxes
    lo_f, hi_f = np.asarray(front.pose.p) - front_half, np.asarray(front.pose.p) + front_half
    face_x = lo_f[0]  # fronts face -x
    ends = np.array([q.pose.p for q in posts])
    along = int(np.argmax(np.ptp(ends, axis=0)))  # 1: a horizontal bar (y), 2: a vertical one (z)
    across = 3 - along
    thickness = 2 * (bar.shape.radius if isinstance(bar.shape, Cylinder) else bar.shape.half_size[0])
    lo, hi = np.empty(3), np.empty(3)
    lo[0], hi[0] = face_x - proud, face_x + 0.001  # 1 mm into the front, as posts and lips are
    post_r = posts[0].shape.radius
    lo[along] = ends[:, along].min() - post_r - extra * low_share
    hi[along] = ends[:, along].max() + post_r + extra * (1.0 - low_share)
    half_w = max(width_ratio * thickness, 2 * post_r + 0.004) / 2
    centre = float(bar.pose.p[across])
    lo[across], hi[across] = centre - half_w, centre + half_w
    for k in (along, across):  # inside the front's face
        lo[k] = max(lo[k], lo_f[k] + MOUNT_EDGE_MARGIN_M)
        hi[k] = min(hi[k], hi_f[k] - MOUNT_EDGE_MARGIN_M)
    plate = _box("handle_mount", lo, hi, bar.color)
    moved = [replace(p, pose=replace(p.pose, p=(p.pose.p[0] - proud, p.pose.p[1], p.pose.p[2])))
             if p is bar or any(p is q for q in posts) else p for p in parts]
    return moved + [plate]
