"""Procedural buckets for MoveBucket.

Frame: the root link ``body`` has its origin at the centre of the bottom face (z = 0 on the
floor), z up; the handle pivots lie on the +y and -y sides. The handle link ``handle`` turns
about the axis through the two pivots (the body's y axis); at 0 it stands upright.

The body is open at the top: its wall is a ring of tilted boxes (a tapered or straight
frustum) that overlap at the corners, so a ball cannot slip through, on a disc-shaped bottom.
The rim comes in two styles, chosen by the seed's parity so that each split holds about half
of each:
- ``thin_lip`` (even seeds): a thin wall with a small rolled lip, radial thickness 1-2 cm, which
  a Panda gripper (fingers open 8 cm) can pinch;
- ``wide_lip`` (odd seeds): a closed hollow lip at least 9 cm wide and 9 cm tall, too thick to
  pinch from any side; the wall below it cannot be reached from above either.

Size: like PartNet-Mobility the model is normalised (bounding-box diagonal about 2) and the
task's scale multiplies it; the contract scale is 0.3, so the ranges below are metres at 0.3
and give real buckets 25-35 cm tall and 25-42 cm across. Contract facts (docs/tasks.md,
MoveBucket): density 1000, surface friction 0.5. The handle's natural range here is
[-pi/2, pi/2] (lying down on either side); the task shrinks it by 10 % at each end.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .chair import spec_bounds, yaw_pitch_quat
from .spec import ArticulationSpec, Box, Cylinder, JointSpec, LinkSpec, Part, Pose, quat_about

BUCKET_DENSITY = 1000.0  # docs/tasks.md MoveBucket
BUCKET_SURFACE_FRICTION = 0.5  # docs/tasks.md MoveBucket
BUCKET_SCALE = 0.3  # docs/tasks.md MoveBucket: the design ranges are metres at this scale
HANDLE_NATURAL_RANGE = (-np.pi / 2, np.pi / 2)
GRIPPER_OPENING = 0.08  # Panda fingers open 8 cm: a rim thinner than this can be pinched
RIM_STYLES = ("thin_lip", "wide_lip")

Color = tuple[float, float, float, float]
PLASTIC_COLORS = ((0.85, 0.15, 0.12), (0.15, 0.35, 0.75), (0.95, 0.75, 0.10), (0.20, 0.60, 0.25),
                  (0.90, 0.90, 0.88), (0.20, 0.20, 0.22), (0.95, 0.50, 0.10))
METAL_COLORS = ((0.72, 0.73, 0.75), (0.55, 0.56, 0.58))
HANDLE_COLORS = ((0.10, 0.10, 0.10), (0.75, 0.76, 0.78), (0.60, 0.45, 0.30))


@dataclass(frozen=True)
class _Design:
    style: str
    height: float  # wall top above the floor
    r_top: float  # inner radius at the top
    r_bot: float  # inner radius at the bottom
    wall_t: float
    bottom_t: float
    segments: int
    lip_w: float  # radial width of the lip beyond the wall's outer face
    lip_h: float  # vertical size of the lip
    pivot_drop: float  # handle pivots below the rim
    handle_rise: float  # arc height / arc half-width
    wire_r: float
    handle_segments: int
    grip: bool
    body_color: Color
    handle_color: Color


def _color(rgb, rng: np.random.Generator, amount: float = 0.04) -> Color:
    c = np.clip(np.asarray(rgb) + rng.uniform(-amount, amount, 3), 0.0, 1.0)
    return (float(c[0]), float(c[1]), float(c[2]), 1.0)


def rim_style_of(seed: int) -> str:
    """Even seeds: graspable thin lip; odd seeds: a lip too wide to pinch."""
    return RIM_STYLES[int(seed) % 2]


def _sample_design(rng: np.random.Generator, style: str) -> _Design:
    u = lambda lo, hi: float(rng.uniform(lo, hi))  # noqa: E731
    wall_t = u(0.006, 0.010)
    if style == "thin_lip":
        r_top, lip_w, lip_h = u(0.13, 0.18), u(0.003, 0.010), u(0.010, 0.018)
    else:  # rim thickness wall_t + lip_w in [0.09, 0.10]; lip as tall as it is wide
        r_top = u(0.095, 0.11)
        rim = u(0.09, 0.10)
        lip_w, lip_h = rim - wall_t, u(0.09, 0.10)
    metal = style == "thin_lip" and rng.random() < 0.3
    body_rgb = METAL_COLORS[int(rng.integers(len(METAL_COLORS)))] if metal else \
        PLASTIC_COLORS[int(rng.integers(len(PLASTIC_COLORS)))]
    return _Design(
        style=style, height=u(0.25, 0.34), r_top=r_top, r_bot=r_top * u(0.72, 1.0), wall_t=wall_t,
        bottom_t=u(0.010, 0.018), segments=int(rng.integers(16, 25)), lip_w=lip_w, lip_h=lip_h,
        pivot_drop=u(0.025, 0.05), handle_rise=u(0.7, 1.1), wire_r=u(0.003, 0.005),
        handle_segments=int(rng.integers(12, 17)), grip=bool(rng.random() < 0.5),
        body_color=_color(body_rgb, rng),
        handle_color=_color(HANDLE_COLORS[int(rng.integers(len(HANDLE_COLORS)))], rng),
    )


# --------------------------------------------------------------------------------------------
# Geometry helpers (design units times k)
# --------------------------------------------------------------------------------------------
def _inner_radius(d: _Design, z: float) -> float:
    return d.r_bot + (d.r_top - d.r_bot) * z / d.height


def _ring(name: str, d: _Design, k: float, r_in_lo: float, r_in_hi: float, z_lo: float, z_hi: float,
          thickness: float, color: Color) -> list[Part]:
    """A ring of ``d.segments`` boxes: a frustum shell whose inner face runs from radius
    ``r_in_lo`` at ``z_lo`` to ``r_in_hi`` at ``z_hi``. Boxes are as wide as the outer face's
    polygon side plus a margin, so neighbours overlap and leave no gap."""
    n = d.segments
    lean = np.arctan2(r_in_hi - r_in_lo, z_hi - z_lo)
    slant = np.hypot(r_in_hi - r_in_lo, z_hi - z_lo)
    r_mid = (r_in_lo + r_in_hi) / 2 + thickness / 2 * np.cos(lean)
    z_mid = (z_lo + z_hi) / 2 - thickness / 2 * np.sin(lean)
    half_w = (max(r_in_lo, r_in_hi) + thickness) * np.tan(np.pi / n) * 1.04
    parts = []
    for i in range(n):
        yaw = 2 * np.pi * i / n
        centre = (k * r_mid * np.cos(yaw), k * r_mid * np.sin(yaw), k * z_mid)
        parts.append(Part(f"{name}_{i}", Box((k * thickness / 2, k * half_w, k * slant / 2)),
                          Pose(tuple(float(c) for c in centre), yaw_pitch_quat(yaw, lean)), color))
    return parts


def _flat_ring(name: str, d: _Design, k: float, r_lo: float, r_hi: float, z_lo: float, z_hi: float,
               color: Color) -> list[Part]:
    """A flat annulus between radii ``r_lo`` and ``r_hi`` (boxes, overlapping)."""
    n = d.segments
    half_w = r_hi * np.tan(np.pi / n) * 1.04
    parts = []
    for i in range(n):
        yaw = 2 * np.pi * i / n
        r = (r_lo + r_hi) / 2
        centre = (k * r * np.cos(yaw), k * r * np.sin(yaw), k * (z_lo + z_hi) / 2)
        parts.append(Part(f"{name}_{i}", Box((k * (r_hi - r_lo) / 2, k * half_w, k * (z_hi - z_lo) / 2)),
                          Pose(tuple(float(c) for c in centre), quat_about((0, 0, 1), yaw)), color))
    return parts


def _outer_radius_top(d: _Design) -> float:
    return d.r_top + d.wall_t + d.lip_w


def _pivot(d: _Design) -> tuple[float, float]:
    """(radius, height) of the handle pivots: just outside the lip."""
    if d.style == "wide_lip":
        return _outer_radius_top(d) + 0.012, d.height - d.lip_h / 2
    z = d.height - d.pivot_drop
    return _inner_radius(d, z) + d.wall_t + 0.012, z


# --------------------------------------------------------------------------------------------
# Links
# --------------------------------------------------------------------------------------------
def _body_parts(d: _Design, k: float) -> list[Part]:
    c = d.body_color
    bottom = Part("bucket_bottom", Cylinder(k * (d.r_bot + d.wall_t), k * d.bottom_t / 2),
                  Pose((0.0, 0.0, k * d.bottom_t / 2), quat_about((0, 1, 0), -np.pi / 2)), c)
    parts = [bottom] + _ring("bucket_wall", d, k, d.r_bot, d.r_top, 0.0, d.height, d.wall_t, c)
    outer = d.r_top + d.wall_t
    if d.style == "thin_lip":
        parts += _flat_ring("bucket_rim", d, k, outer - 0.002, outer + d.lip_w, d.height - d.lip_h, d.height, c)
    else:  # closed hollow lip: top annulus, outer skirt, bottom annulus
        skin = d.wall_t
        lo = d.height - d.lip_h
        parts += _flat_ring("bucket_rim_top", d, k, outer - 0.002, _outer_radius_top(d), d.height - skin, d.height, c)
        parts += _ring("bucket_rim_skirt", d, k, _outer_radius_top(d) - skin, _outer_radius_top(d) - skin, lo,
                       d.height, skin, c)
        lo_wall_outer = _inner_radius(d, lo) + d.wall_t
        parts += _flat_ring("bucket_rim_under", d, k, lo_wall_outer - 0.002, _outer_radius_top(d), lo, lo + skin, c)
    r_p, z_p = _pivot(d)
    for s in (1, -1):  # ears that carry the handle pivots, bridging wall (or lip) and pivot
        r_in = _inner_radius(d, z_p) + d.wall_t if d.style == "thin_lip" else _outer_radius_top(d)
        parts.append(Part(f"bucket_ear_{'left' if s > 0 else 'right'}",
                          Box((k * 0.015, k * (r_p - r_in + 0.004) / 2, k * 0.018)),
                          Pose((0.0, float(s * k * (r_p + r_in) / 2), k * z_p)), c))
    return parts


def _handle_points(d: _Design) -> np.ndarray:
    """Arc from the -y pivot over the top to the +y pivot, in the handle frame (pivot axis = y)."""
    r_p, _ = _pivot(d)
    t = np.linspace(np.pi, 0.0, d.handle_segments + 1)
    return np.stack([np.zeros_like(t), r_p * np.cos(t), d.handle_rise * r_p * np.sin(t)], axis=1)


def _handle_parts(d: _Design, k: float) -> list[Part]:
    pts = _handle_points(d)
    parts = []
    for i in range(len(pts) - 1):
        a, b = pts[i], pts[i + 1]
        seg = b - a
        length = float(np.linalg.norm(seg)) + 2 * d.wire_r  # overlap at the joints of the arc
        roll = float(np.arctan2(seg[2], seg[1]))  # angle of the segment in the y-z plane
        q = quat_about((1, 0, 0), roll)  # box y axis along the segment
        parts.append(Part(f"handle_wire_{i}", Box((k * d.wire_r, k * length / 2, k * d.wire_r)),
                          Pose(tuple(float(k * v) for v in (a + b) / 2), q), d.handle_color))
    if d.grip:
        apex = pts[len(pts) // 2]
        parts.append(Part("handle_grip", Cylinder(k * 0.012, k * 0.05),
                          Pose(tuple(float(k * v) for v in apex), quat_about((0, 0, 1), np.pi / 2)), d.handle_color))
    return parts


# --------------------------------------------------------------------------------------------
# Public entry point
# --------------------------------------------------------------------------------------------
def generate_bucket(seed: int, scale: float = BUCKET_SCALE) -> ArticulationSpec:
    """An open bucket with a handle; sizes are the reference design times ``scale / 0.3``.
    Deterministic in its arguments."""
    if not scale > 0:
        raise ValueError(f"scale must be positive, got {scale!r}")
    rng = np.random.default_rng(seed)
    d = _sample_design(rng, rim_style_of(seed))
    k = scale / BUCKET_SCALE
    _, z_p = _pivot(d)
    body = LinkSpec("body", _body_parts(d, k))
    handle = LinkSpec("handle", _handle_parts(d, k))
    joint = JointSpec("handle_pivot", "revolute", "body", "handle", Pose((0.0, 0.0, k * z_p)), axis=(0.0, 1.0, 0.0),
                      lower=HANDLE_NATURAL_RANGE[0], upper=HANDLE_NATURAL_RANGE[1])
    spec = ArticulationSpec(f"bucket_{seed}", [body, handle], [joint], density=BUCKET_DENSITY,
                            friction=BUCKET_SURFACE_FRICTION)
    spec.meta = _meta(spec, d, k, seed, scale)
    spec.validate()
    return spec


def _meta(spec: ArticulationSpec, d: _Design, k: float, seed: int, scale: float) -> dict:
    lo, hi = spec_bounds(spec, links=["body"])
    rim_thickness = k * (d.wall_t + d.lip_w)
    return {
        "category": "bucket",
        "seed": int(seed),
        "scale": float(scale),
        "body_link": "body",
        "handle_link": "handle",
        "handle_joint": "handle_pivot",
        "handle_natural_range": list(HANDLE_NATURAL_RANGE),
        "rim_style": d.style,
        "rim_height": float(k * d.height),
        "rim_thickness": float(rim_thickness),
        "graspable": bool(rim_thickness < GRIPPER_OPENING),
        "body_bbox": [lo.tolist(), hi.tolist()],
        "inner_radius_top": float(k * d.r_top),
        "inner_radius_bottom": float(k * d.r_bot),
        "floor_height": float(k * d.bottom_t),
        "outer_diameter": float(hi[0] - lo[0]),
        "frame": "root = body; origin at the bottom centre, z up; handle pivots on the y axis",
    }
