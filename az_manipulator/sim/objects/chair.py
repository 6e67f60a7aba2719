"""Procedural swivel office chairs for PushChair.

Frame: the root link is the five-star base; its origin lies on the column axis at floor level
(z = 0 is the bottom of the wheels) and the seat faces +x when the seat swivel joint is at 0
(the backrest is on the -x side). Left/right do not matter for a chair.

Links: ``base`` (hub, five spokes, gas-lift tube) -> ``caster_k`` (vertical continuous swivel at
the spoke tip) -> ``wheel_k`` (horizontal continuous axle, trailing the swivel axis so the wheel
turns into the direction of motion, as a real caster does); ``base`` -> ``seat`` (vertical
continuous swivel at the top of the tube: piston, mechanism, seat, optional armrests) ->
``backrest`` (fixed to the seat, possibly tilted back).

Size follows PartNet-Mobility: the normalised model's bounding-box diagonal is 2.0 and the task's
scale multiplies it. PushChair's contract scale is 0.8, so every chair's diagonal is 1.6 m: the
design ranges below are metres at that scale, chosen so that a realistic high-back office chair
(footprint ~0.7 m, seat ~0.5 m high) meets the diagonal with a total height of 1.1-1.3 m, as the
original PartNet chairs did. Contract facts (docs/tasks.md, PushChair): density 200, surface
friction 0.1, wheels friction 1.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .spec import ArticulationSpec, Box, Cylinder, JointSpec, LinkSpec, Part, Pose, Sphere, quat_about

CHAIR_DENSITY = 200.0  # docs/tasks.md PushChair
CHAIR_SURFACE_FRICTION = 0.1  # docs/tasks.md PushChair
WHEEL_FRICTION = 1.0  # docs/tasks.md PushChair: the wheels grip (surface friction 1), the rest slides (0.1)
CHAIR_SCALE = 0.8  # docs/tasks.md PushChair: the design ranges are metres at this scale
NORMALIZED_DIAGONAL = 2.0  # PartNet-Mobility normalisation of the bounding box
N_CASTERS = 5
BACKREST_STYLES = ("panel", "lumbar_split", "headrest", "tapered")
# Seat link frame: the direction the seat faces (for the task's placement of the chair).
SEAT_FRONT_AXIS = (1.0, 0.0, 0.0)

Color = tuple[float, float, float, float]
UPHOLSTERY_COLORS = ((0.08, 0.08, 0.09), (0.20, 0.22, 0.28), (0.35, 0.12, 0.10), (0.15, 0.25, 0.40),
                     (0.45, 0.45, 0.47), (0.30, 0.20, 0.12), (0.12, 0.30, 0.20))
FRAME_COLORS = ((0.06, 0.06, 0.06), (0.75, 0.76, 0.78), (0.30, 0.30, 0.32))

_UP = (0.0, 0.0, 1.0)
_VERTICAL_ROD = quat_about((0, 1, 0), -np.pi / 2)  # cylinder x axis -> z
_SIDEWAYS_ROD = quat_about((0, 0, 1), np.pi / 2)  # cylinder x axis -> y


# --------------------------------------------------------------------------------------------
# Design: every random choice of one chair, metres at CHAIR_SCALE
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Design:
    wheel_r: float
    wheel_w: float
    twin_wheels: bool
    trail: float  # horizontal offset swivel axis -> axle
    fork_h: float  # swivel pivot height above the axle
    reach: float  # column axis -> caster swivel axis
    base_phase: float  # yaw of the first spoke
    hub_r: float
    hub_h: float
    hub_z: float  # hub bottom
    spoke_w: float
    spoke_t: float
    tube_r: float
    seat_h: float  # top of the cushion
    cushion_t: float
    seat_w: float
    seat_d: float
    seat_x: float  # cushion centre ahead of the column axis
    mech_h: float
    back_style: str
    back_w: float
    back_t: float
    back_gap: float  # seat top -> backrest bottom
    back_tilt: float  # rad, top leaning back
    back_top: float  # height of the backrest top above the floor
    armrests: bool
    arm_h: float  # pad top above the seat top
    arm_len: float
    caster_yaw: tuple[float, ...]  # resting swivel angles (the original stored settled qpos too)
    upholstery: Color
    frame: Color


def _color(rgb, rng: np.random.Generator, amount: float = 0.03) -> Color:
    c = np.clip(np.asarray(rgb) + rng.uniform(-amount, amount, 3), 0.0, 1.0)
    return (float(c[0]), float(c[1]), float(c[2]), 1.0)


def _sample_design(rng: np.random.Generator) -> _Design:
    u = lambda lo, hi: float(rng.uniform(lo, hi))  # noqa: E731
    wheel_r = u(0.025, 0.035)
    return _Design(
        wheel_r=wheel_r, wheel_w=u(0.018, 0.026), twin_wheels=bool(rng.random() < 0.5),
        trail=u(0.02, 0.03), fork_h=u(0.02, 0.03),
        reach=u(0.29, 0.34), base_phase=u(-np.pi, np.pi),
        hub_r=u(0.04, 0.06), hub_h=u(0.05, 0.07), hub_z=u(0.09, 0.12),
        spoke_w=u(0.035, 0.05), spoke_t=u(0.025, 0.035), tube_r=u(0.025, 0.035),
        seat_h=u(0.45, 0.54), cushion_t=u(0.06, 0.10), seat_w=u(0.46, 0.56), seat_d=u(0.44, 0.52),
        seat_x=u(0.0, 0.04), mech_h=u(0.035, 0.055),
        back_style=BACKREST_STYLES[int(rng.integers(len(BACKREST_STYLES)))],
        back_w=u(0.40, 0.52), back_t=u(0.04, 0.08), back_gap=u(0.04, 0.12), back_tilt=u(0.04, 0.30),
        back_top=1.15,  # provisional; solved for the diagonal in generate_chair
        armrests=bool(rng.random() < 0.6), arm_h=u(0.18, 0.26), arm_len=u(0.22, 0.30),
        caster_yaw=tuple(float(a) for a in rng.uniform(-np.pi, np.pi, N_CASTERS)),
        upholstery=_color(UPHOLSTERY_COLORS[int(rng.integers(len(UPHOLSTERY_COLORS)))], rng),
        frame=_color(FRAME_COLORS[int(rng.integers(len(FRAME_COLORS)))], rng, 0.01),
    )


# --------------------------------------------------------------------------------------------
# Parts (design units scaled by k)
# --------------------------------------------------------------------------------------------
def _box(name, centre, half, color, q=(1.0, 0.0, 0.0, 0.0)) -> Part:
    return Part(name, Box(tuple(float(h) for h in half)), Pose(tuple(float(c) for c in centre), q), color)


def _rod(name, centre, q, radius, length, color) -> Part:
    return Part(name, Cylinder(float(radius), float(length) / 2), Pose(tuple(float(c) for c in centre), q), color)


def _pivot_z(d: _Design) -> float:
    return d.wheel_r + d.fork_h


def _seat_joint_z(d: _Design) -> float:
    return d.seat_h - d.cushion_t - 0.015 - d.mech_h


def _base_parts(d: _Design, k: float) -> list[Part]:
    parts = [_rod("base_hub", (0, 0, k * (d.hub_z + d.hub_h / 2)), _VERTICAL_ROD, k * d.hub_r, k * d.hub_h, d.frame)]
    tube_lo, tube_hi = d.hub_z + d.hub_h, _seat_joint_z(d)
    parts.append(_rod("gas_lift_tube", (0, 0, k * (tube_lo + tube_hi) / 2), _VERTICAL_ROD, k * d.tube_r,
                      k * (tube_hi - tube_lo), d.frame))
    tip_z = _pivot_z(d) + 0.008 + d.spoke_t / 2
    root_z = d.hub_z + d.spoke_t / 2
    r0 = d.hub_r * 0.5
    length = np.hypot(d.reach - r0, root_z - tip_z)
    slope = np.arctan2(root_z - tip_z, d.reach - r0)  # spokes fall towards the casters
    for i in range(N_CASTERS):
        yaw = d.base_phase + 2 * np.pi * i / N_CASTERS
        q = yaw_pitch_quat(yaw, slope)
        mid_r, mid_z = (d.reach + r0) / 2 + 0.01, (root_z + tip_z) / 2
        centre = (k * mid_r * np.cos(yaw), k * mid_r * np.sin(yaw), k * mid_z)
        parts.append(_box(f"base_leg_{i}", centre, (k * (length / 2 + 0.02), k * d.spoke_w / 2, k * d.spoke_t / 2),
                          d.frame, q))
    return parts


def yaw_pitch_quat(yaw: float, pitch: float):
    """Rotation: pitch about y (a positive angle tips +x down and leans +z towards +x), then yaw about z."""
    yq = Pose(q=quat_about(_UP, yaw))
    pq = Pose(q=quat_about((0, 1, 0), pitch))
    return (yq * pq).q


def _caster_parts(d: _Design, k: float) -> list[Part]:
    """Swivel link, frame at the swivel pivot with x pointing along the trail."""
    fork_h = d.fork_h + 0.004
    return [
        _rod("caster_stem", (0, 0, k * 0.01), _VERTICAL_ROD, k * 0.008, k * 0.02, d.frame),
        _box("caster_fork", (k * d.trail * 0.6, 0, -k * fork_h / 2), (k * (d.trail * 0.6 + d.wheel_r * 0.5),
             k * (d.wheel_w * (1.1 if not d.twin_wheels else 0.45)), k * fork_h / 2), d.frame),
    ]


def _wheel_parts(d: _Design, k: float) -> list[Part]:
    """Wheel link, frame on the axle (axis y). Visuals are named 'wheel' (PartNet semantics).

    The wheel collides as a sphere of the wheel's radius: a point contact, like a crowned rubber
    tyre. A flat cylinder touches the floor along its width, and that scrub torque can exceed what
    the caster's trail produces, so the caster would not swivel into the direction of motion.
    (Twin wheels turn independently on a real caster; one sphere stands for the pair.)"""
    dark = (0.05, 0.05, 0.05, 1.0)
    contact = Part("wheel_contact", Sphere(k * d.wheel_r), Pose(), dark, visual=False, friction=WHEEL_FRICTION)
    if not d.twin_wheels:
        rims = [_rod("wheel", (0, 0, 0), _SIDEWAYS_ROD, k * d.wheel_r, k * d.wheel_w, dark)]
    else:
        half_gap = d.wheel_w * 0.55
        rims = [_rod(f"wheel_{side}", (0, sign * k * (half_gap + d.wheel_w * 0.25), 0), _SIDEWAYS_ROD,
                     k * d.wheel_r, k * d.wheel_w * 0.5, dark) for side, sign in (("left", 1), ("right", -1))]
    return [replace(p, collision=False, friction=WHEEL_FRICTION) for p in rims] + [contact]


def _seat_parts(d: _Design, k: float) -> list[Part]:
    """Seat link, frame on the swivel joint at the top of the gas-lift tube."""
    z_pan = d.mech_h + 0.0075  # pan centre above the joint
    z_cushion = d.mech_h + 0.015 + d.cushion_t / 2
    parts = [
        _rod("seat_piston", (0, 0, k * 0.0), _VERTICAL_ROD, k * d.tube_r * 0.7, k * 0.10, d.frame),
        _box("seat_mechanism", (0, 0, k * d.mech_h / 2), (k * 0.11, k * 0.09, k * d.mech_h / 2), d.frame),
        _box("seat_pan", (k * d.seat_x, 0, k * z_pan), (k * d.seat_d / 2 * 0.95, k * d.seat_w / 2 * 0.95, k * 0.0075),
             d.frame),
        _box("seat_cushion", (k * d.seat_x, 0, k * z_cushion),
             (k * d.seat_d / 2, k * d.seat_w / 2, k * d.cushion_t / 2),
             d.upholstery),
    ]
    # The back support arm runs under the seat from the mechanism to behind the cushion.
    back_x = d.seat_x - d.seat_d / 2 - d.back_t / 2 - 0.01
    arm_lo, arm_hi = back_x - 0.02, 0.0
    parts.append(_box("back_support_arm", (k * (arm_lo + arm_hi) / 2, 0, k * d.mech_h / 2),
                      (k * (arm_hi - arm_lo) / 2, k * 0.03, k * 0.012), d.frame))
    if d.armrests:
        parts += _armrest_parts(d, k, z_cushion + d.cushion_t / 2)
    return parts


def _armrest_parts(d: _Design, k: float, seat_top: float) -> list[Part]:
    parts = []
    y = d.seat_w / 2 + 0.025
    post_lo, post_hi = d.mech_h, seat_top + d.arm_h - 0.025
    for s, side in ((1, "left"), (-1, "right")):
        parts.append(_box(f"armrest_post_{side}", (k * (d.seat_x - 0.03), s * k * y, k * (post_lo + post_hi) / 2),
                          (k * 0.02, k * 0.015, k * (post_hi - post_lo) / 2), d.frame))
        parts.append(_box(f"armrest_pad_{side}", (k * (d.seat_x - 0.02), s * k * y, k * (post_hi + 0.0125)),
                          (k * d.arm_len / 2, k * 0.035, k * 0.0125), d.upholstery))
        parts.append(_box(f"armrest_bracket_{side}", (k * (d.seat_x - 0.03), s * k * (y - 0.02), k * d.mech_h),
                          (k * 0.02, k * 0.03, k * 0.01), d.frame))
    return parts


def _back_mount(d: _Design) -> tuple[tuple[float, float, float], float]:
    """Backrest frame (in the seat frame): bottom centre of the panel, tilted back by back_tilt."""
    x = d.seat_x - d.seat_d / 2 - d.back_t / 2 - 0.01
    z = d.mech_h + 0.015 + d.cushion_t + d.back_gap
    return (x, 0.0, z), d.back_tilt


def _back_height(d: _Design) -> float:
    """Panel length along its own (tilted) axis that puts the top at back_top."""
    (_, _, z0), tilt = _back_mount(d)
    bottom = _seat_joint_z(d) + z0
    return max((d.back_top - bottom) / np.cos(tilt), 0.25)


def _backrest_parts(d: _Design, k: float) -> list[Part]:
    """Backrest link: the panel stands along its local z from z = 0; the spine sits behind it."""
    h, w, t, c = _back_height(d), d.back_w, d.back_t, d.upholstery
    (_, _, z0), _ = _back_mount(d)
    spine_lo = -(z0 - d.mech_h / 2) / np.cos(d.back_tilt)  # reaches down to the support arm
    parts = [_box("backrest_spine", (-k * (t / 2 + 0.012), 0, k * (spine_lo + 0.25 * h) / 2),
                  (k * 0.012, k * 0.03, k * (0.25 * h - spine_lo) / 2), d.frame)]
    if d.back_style == "panel":
        parts.append(_box("backrest", (0, 0, k * h / 2), (k * t / 2, k * w / 2, k * h / 2), c))
    elif d.back_style == "lumbar_split":
        low = 0.35 * h
        parts.append(_box("backrest_lumbar", (0, 0, k * low / 2), (k * t / 2, k * w * 0.45, k * low / 2), c))
        parts.append(_box("backrest_upper", (0, 0, k * (low + 0.02 + (h - low - 0.02) / 2)),
                          (k * t / 2, k * w / 2, k * (h - low - 0.02) / 2), c))
        parts.append(_box("backrest_spine_upper", (-k * (t / 2 + 0.012), 0, k * h * 0.45),
                          (k * 0.012, k * 0.03, k * h * 0.2), d.frame))
    elif d.back_style == "headrest":
        head_h, neck = 0.14 * h + 0.04, 0.05
        panel_h = h - head_h - neck
        parts.append(_box("backrest", (0, 0, k * panel_h / 2), (k * t / 2, k * w / 2, k * panel_h / 2), c))
        parts.append(_box("backrest_neck", (-k * t * 0.25, 0, k * (panel_h + neck / 2)),
                          (k * t * 0.25, k * 0.03, k * (neck / 2 + 0.01)), d.frame))
        parts.append(_box("backrest_headrest", (0, 0, k * (h - head_h / 2)),
                          (k * t / 2, k * w * 0.32, k * head_h / 2), c))
    else:  # tapered: stacked bands narrowing towards the shoulders
        n = 4
        band = h / n
        for i in range(n):
            wi = w * (1.0 - 0.1 * i)
            parts.append(_box(f"backrest_band_{i}", (0, 0, k * (band * i + band / 2)),
                              (k * t / 2, k * wi / 2, k * band / 2 * 1.02), c))
    return parts


# --------------------------------------------------------------------------------------------
# Assembly
# --------------------------------------------------------------------------------------------
def _assemble(d: _Design, k: float, seed: int) -> ArticulationSpec:
    links = [LinkSpec("base", _base_parts(d, k))]
    joints = []
    pivot_z = _pivot_z(d)
    for i in range(N_CASTERS):
        yaw = d.base_phase + 2 * np.pi * i / N_CASTERS
        p = (k * d.reach * np.cos(yaw), k * d.reach * np.sin(yaw), k * pivot_z)
        links.append(LinkSpec(f"caster_{i}", _caster_parts(d, k)))
        joints.append(JointSpec(f"caster_swivel_{i}", "continuous", "base", f"caster_{i}",
                                Pose(p, quat_about(_UP, yaw)), axis=_UP))
        links.append(LinkSpec(f"wheel_{i}", _wheel_parts(d, k)))
        joints.append(JointSpec(f"caster_wheel_{i}", "continuous", f"caster_{i}", f"wheel_{i}",
                                Pose((k * d.trail, 0.0, -k * d.fork_h)), axis=(0.0, 1.0, 0.0)))
    links.append(LinkSpec("seat", _seat_parts(d, k)))
    joints.append(JointSpec("seat_swivel", "continuous", "base", "seat", Pose((0.0, 0.0, k * _seat_joint_z(d))),
                            axis=_UP))
    mount, tilt = _back_mount(d)
    links.append(LinkSpec("backrest", _backrest_parts(d, k)))
    joints.append(JointSpec("backrest_mount", "fixed", "seat", "backrest",
                            Pose(tuple(k * v for v in mount), quat_about((0, 1, 0), -tilt))))
    return ArticulationSpec(f"chair_{seed}", links, joints, density=CHAIR_DENSITY, friction=CHAIR_SURFACE_FRICTION)


def _meta(spec: ArticulationSpec, d: _Design, k: float, seed: int, scale: float) -> dict:
    lo, hi = spec_bounds(spec)
    swivels = [f"caster_swivel_{i}" for i in range(N_CASTERS)]
    wheels = [f"caster_wheel_{i}" for i in range(N_CASTERS)]
    return {
        "category": "chair",
        "seed": int(seed),
        "scale": float(scale),
        "base_link": "base",
        "seat_link": "seat",
        "backrest_link": "backrest",
        "seat_joint": "seat_swivel",
        "caster_swivel_joints": swivels,
        "wheel_joints": wheels,
        "caster_joints": swivels + wheels,
        "wheel_links": [f"wheel_{i}" for i in range(N_CASTERS)],
        "initial_qpos": {**{n: a for n, a in zip(swivels, d.caster_yaw)}, **{n: 0.0 for n in wheels},
                         "seat_swivel": 0.0},
        "seat_front_axis": list(SEAT_FRONT_AXIS),
        "seat_height": float(k * d.seat_h),
        "height": float(hi[2] - lo[2]),
        "bounds": [lo.tolist(), hi.tolist()],
        "wheel_radius": float(k * d.wheel_r),
        "backrest_style": d.back_style,
        "armrests": d.armrests,
        "frame": "root = base; origin on the column axis at floor level; seat faces +x at seat_swivel 0",
    }


def link_poses(spec: ArticulationSpec) -> dict[str, Pose]:
    """Root-frame pose of every link with all joints at 0."""
    poses = {spec.links[0].name: Pose()}
    for lk in spec.links[1:]:
        chain, name = [], lk.name
        while name not in poses:
            j = spec.joint_of(name)
            chain.append(j)
            name = j.parent
        for j in reversed(chain):
            poses[j.child] = poses[j.parent] * j.origin
    return poses


def _part_half_extents(part: Part, rot: np.ndarray) -> np.ndarray:
    """Half extents of a part's exact AABB once its frame is rotated by ``rot``."""
    s = part.shape
    r = rot @ part.pose.matrix()[:3, :3]
    if isinstance(s, Box):
        return np.abs(r) @ np.asarray(s.half_size)
    if isinstance(s, Sphere):
        return np.full(3, s.radius)
    a = r[:, 0]  # Cylinder: along its local x
    return np.abs(a) * s.half_length + np.sqrt(np.clip(1 - a ** 2, 0, 1)) * s.radius


def spec_bounds(spec: ArticulationSpec, links: list[str] | None = None,
                collision_only: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Root-frame AABB (exact) of the parts of ``links`` (all links by default) with all joints at 0."""
    poses = link_poses(spec)
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for lk in spec.links:
        if links is not None and lk.name not in links:
            continue
        m = poses[lk.name].matrix()
        for part in lk.parts:
            if collision_only and not part.collision:
                continue
            c = m[:3, :3] @ np.asarray(part.pose.p) + m[:3, 3]
            h = _part_half_extents(part, m[:3, :3])
            lo, hi = np.minimum(lo, c - h), np.maximum(hi, c + h)
    return lo, hi


def _diagonal(spec: ArticulationSpec) -> float:
    lo, hi = spec_bounds(spec, collision_only=False)
    return float(np.linalg.norm(hi - lo))


def _solve_back_top(d: _Design) -> _Design:
    """Backrest height that gives the design (at CHAIR_SCALE) the normalised diagonal."""
    target = NORMALIZED_DIAGONAL * CHAIR_SCALE
    probe = _assemble(d, 1.0, 0)
    lo, hi = spec_bounds(probe, collision_only=False)
    dx, dy = hi[0] - lo[0], hi[1] - lo[1]
    top = float(np.sqrt(max(target ** 2 - dx ** 2 - dy ** 2, 0.0)))
    return replace(d, back_top=float(np.clip(top, 1.0, 1.32)))


def generate_chair(seed: int, scale: float = CHAIR_SCALE) -> ArticulationSpec:
    """A swivel office chair; its bounding-box diagonal is ``2.0 * scale`` (PartNet normalisation).
    Deterministic in its arguments."""
    if not scale > 0:
        raise ValueError(f"scale must be positive, got {scale!r}")
    rng = np.random.default_rng(seed)
    design = _solve_back_top(_sample_design(rng))
    # Exact normalisation: the design lands near the diagonal; this removes the remainder.
    k = NORMALIZED_DIAGONAL * scale / _diagonal(_assemble(design, 1.0, seed))
    spec = _assemble(design, k, seed)
    spec.meta = _meta(spec, design, k, seed, scale)
    spec.validate()
    return spec
