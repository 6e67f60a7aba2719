"""Where the gripper should hold a cabinet handle, from the generator's exact part geometry.

Everything here is in the target link's frame. At the closed joint position that frame has the
world's axes (the cabinet stands unrotated), the front faces -x and handles stand off towards -x,
so the gripper always approaches along the link's +x.

Panda finger geometry (measured from the simulator's collision boxes, TCP frame, z = approach):
the finger pads span z in [-0.009, +0.0095] around the TCP, and behind the pads the fingers are
recessed by 7 mm. A bar or knob that sits just behind the pads is caught by them when the
fingers close ("hook" grasp): pulling then presses the handle against the pads' rear faces
instead of relying on friction. A plate-like edge pull has nothing to hook behind, so it is
pinched between the pads.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..objects.spec import ArticulationSpec, Box, Cylinder, Part, Sphere

PAD_REAR_Z = -0.009  # TCP frame: where the finger pads end towards the palm
PAD_TIP_Z = 0.0095  # TCP frame: how far the fingertips reach past the TCP
LINK_X = np.array([1.0, 0.0, 0.0])  # approach direction in the link frame (into the front)
MAIN_PART_PREFIXES = ("handle_bar", "handle_knob", "handle_lip")  # the part the fingers go round


@dataclass(frozen=True)
class HandleGrasp:
    """One way to hold the handle: TCP poses in the link frame and the finger opening."""

    style: str  # "hook" (fingers close behind a bar or knob) or "pinch" (edge-pull plate)
    tcp_in_link: np.ndarray  # 4x4 TCP pose at the grasp, link frame; it moves in along its z axis
    open_finger_m: float  # finger joint target while moving in (0..0.04; 0 = closed)
    part_half_width_m: float  # half the handle's size along the closing axis


def part_half_extents(part: Part) -> np.ndarray:
    """Half sizes of a part's axis-aligned bounding box in the link frame."""
    s = part.shape
    if isinstance(s, Box):
        local = np.asarray(s.half_size, float)
    elif isinstance(s, Cylinder):  # SAPIEN cylinders lie along their local x
        local = np.array([s.half_length, s.radius, s.radius])
    elif isinstance(s, Sphere):
        local = np.full(3, s.radius)
    else:  # pragma: no cover - the Shape union is closed
        raise TypeError(f"unknown shape {type(s).__name__}")
    R = part.pose.matrix()[:3, :3]
    return np.abs(R) @ local


def handle_parts(spec: ArticulationSpec, link_name: str) -> list[Part]:
    parts = [p for p in spec.link(link_name).parts if "handle" in p.name]
    if not parts:
        raise ValueError(f"link {link_name} of {spec.name} has no handle parts")
    return parts


def main_part(parts: list[Part]) -> Part:
    for prefix in MAIN_PART_PREFIXES:
        for p in parts:
            if p.name == prefix or (prefix != "handle_knob" and p.name.startswith(prefix)):
                return p
    raise ValueError(f"no graspable handle part among {[p.name for p in parts]}")


def front_face_x(parts: list[Part]) -> float:
    """x of the front face the handle is mounted on: posts, lips and mount plates reach 1 mm into it."""
    return max(float(np.asarray(p.pose.p)[0] + part_half_extents(p)[0]) for p in parts) - 0.001


def surface_behind_x(parts: list[Part]) -> float:
    """x of the surface right behind the handle, which the fingertips must stop short of: a mount
    plate's front where the bar stands on one (the generator's ``handle_mount``), else the front face."""
    plates = [p for p in parts if p.name == "handle_mount"]
    if plates:
        return min(float(np.asarray(p.pose.p)[0] - part_half_extents(p)[0]) for p in plates)
    return front_face_x(parts)


def tcp_rotation(close_axis: np.ndarray) -> np.ndarray:
    """TCP axes (columns) in the link frame: z along the approach, y along the closing axis."""
    z = LINK_X
    y = np.asarray(close_axis, float)
    return np.column_stack([np.cross(y, z), y, z])


def _pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def handle_grasps(spec: ArticulationSpec, link_name: str, finger_clearance: float, hook_clearance: float,
                  tip_clearance: float) -> list[HandleGrasp]:
    """Candidate grasps of the link's handle: the two rolls about the approach axis (the
    fingers close along +-y of the TCP).

    ``hook_clearance``: gap between the handle's front and the pads' rear faces in a hook grasp;
    ``tip_clearance``: gap the fingertips keep from the surface behind the handle (the front face,
    or the mount plate a bar stands on).
    """
    parts = handle_parts(spec, link_name)
    part = main_part(parts)
    centre = np.asarray(part.pose.p, float)
    half = part_half_extents(part)
    face_x = surface_behind_x(parts)
    tip_limit_x = face_x - tip_clearance - PAD_TIP_Z  # the deepest the TCP may go
    # Close across the handle's thinner side (a horizontal bar: vertically). A round knob:
    # horizontally, so that the pads' 17 mm width lies vertically; a door's knob moves sideways
    # in the pads when the TCP lags along the arc, and would slip out of their side.
    vertical, horizontal = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    axis = vertical if half[2] < half[1] - 1e-6 else horizontal
    if part.name.startswith("handle_lip"):
        style, tcp_x = "pinch", min(centre[0], tip_limit_x)
    else:
        # Handle just behind the pads; if the gap behind it is too shallow, pinch it instead.
        hook_x = centre[0] + half[0] - PAD_REAR_Z + hook_clearance
        style, tcp_x = ("hook", hook_x) if hook_x <= tip_limit_x else ("pinch", min(centre[0], tip_limit_x))
    half_width = float(np.dot(half, axis))
    open_m = float(np.clip(half_width + finger_clearance, 0.0, 0.04))
    p = np.array([tcp_x, centre[1], centre[2]])
    return [HandleGrasp(style, _pose(tcp_rotation(sign * axis), p), open_m, half_width) for sign in (1.0, -1.0)]
