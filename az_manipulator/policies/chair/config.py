"""Typed parameters of the PushChair policy; ``configs/PushChair/default.yaml`` (and the variants
over it) are their one source (no defaults here, so a YAML key cannot silently fall back to code).

Three ``Literal`` fields choose behaviours when the tree is built (a variant is a choice of
classes, not an ``if`` inside a leaf): ``go_behind.when``, ``carry.method``, ``settle.finish``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from az_manipulator.config import load_policy_variant


@dataclass(frozen=True)
class ChairPerceptionParams:
    min_z_m: float  # object points: above this (floor and the target marker's lower half out)
    max_z_m: float  # ... and below this (nothing of a chair is higher)
    max_range_m: float  # ... and this close to the base (the rest of the scene is empty floor)
    cluster_cell_m: float  # connected-component grid that isolates the chair from stray points
    min_points: int  # fewer object points: "not seen"
    seat_band_m: list  # seat-top search: heights [low, high] above the floor
    seat_bin_m: float  # histogram bin of the seat-top search
    seat_half_thickness_m: float  # points this close to the seat-top height belong to its face
    seat_min_points: int
    seat_box_m: list  # seat search region in the robot frame: [x_min, x_max, |y| max]
    seat_width_range_m: list  # a plausible seat is this wide (else it is not the seat) ...
    seat_min_depth_m: float  # ... and shows at least this much of its depth
    view_cut_margin_m: float  # outline edges this close to the nearest seen point are the camera's cut
    min_edge_length_m: float  # seat outline edges must add up to this for a turn estimate
    front_edge_depth_m: float  # points this close to the front edge give its ends
    front_to_root_m: float  # chair root this far behind the seat's front edge
    seat_max_ahead_m: float  # a seat centre farther ahead than this is a glimpse, not a view
    tilt_min_spread_m: float  # seat tilt only from a face this wide (2 sigma) in every direction
    extent_percentile: float  # edges as robust percentiles of the points


@dataclass
class ChairBelief:
    """How the per-step estimates become one chair position."""
    sources: list  # estimators to use: "frame" (backrest PCA, from behind) and/or "seat" (from above)
    smoothing: float  # new estimate weight in the running mean (1: take each step's as it is)
    gate_m: float  # an estimate this far from the belief is an outlier (once the belief exists)
    reset_after_misses: int  # ... unless this many in a row disagree: then the belief was wrong
    seat_frame_agree_m: float  # chair free: a seat view this far from the PCA view is not the seat


@dataclass
class HugPosture:
    """Both hands beside the chair, low: the chair between the arms, its back against the body."""
    hand_forward_m: float  # TCP ahead of the base centre
    hand_lateral_m: list  # TCP this far to each side; the narrowest of these whose sweep is clear of
    # the chair is used (a chair turned to the robot is wider in its frame)
    hand_height_m: float  # TCP above the floor (seat height: pushing low does not tip the chair)
    body_height_m: float  # height actuator (the body column's top: it meets the chair's back)
    approach: list  # TCP approach axis in the robot frame (forward: the fingers point ahead)
    closing: list  # finger closing axis (vertical: the flat of the hand faces the chair)
    pos_tol_m: float
    rot_tol_rad: float
    reached_rad: float  # arm joints within this of the posture ...
    height_tol_m: float  # ... and the height actuator within this: reached


@dataclass
class GoBehind:
    """Before the hug: stand on the chair's far side from the target, so it is pushed ahead of the
    body, not dragged sideways by one hand (it slips out between the arms)."""
    when: Literal["target_off_line", "never"]  # never: hug from where the robot stands (the seed's)
    max_angle_rad: float  # go round when the target lies more than this off the line robot -> chair
    done_angle_rad: float  # ... until it lies within this
    min_distance_m: float  # only when the chair is at least this far from the target (not to nudge)
    radius_min_m: float  # circle the chair at least this far from its centre (start-pose arms clear it)
    speed_m_s: float  # speed along the circle
    step_rad: float  # the circle waypoint leads the robot's bearing by at most this


@dataclass
class Approach:
    sweep_x_m: list  # the hands' sweep while the arms swing in (robot frame): x from, x to ...
    sweep_margin_m: float  # ... |y| beyond the posture's hand_lateral minus this ...
    sweep_z_max_m: float  # ... and below this height
    sweep_clearance_m: float  # no posture's sweep clear and the chair this close: back away ...
    back_off_speed_m_s: float  # ... at this speed
    face_tol_rad: float  # facing the chair within this: ready to engage
    free_turn_rate_rad_s: float  # base turn rate with nothing in the hands
    engage_speed_m_s: float
    engage_slow_gain_per_s: float  # speed = gain x gap to the chair's back, near it ...
    engage_min_speed_m_s: float  # ... but not below this (contact must still be made)
    engaged_rear_m: float  # caged when the chair's rear is this close ahead of the base centre
    engaged_centre_m: float  # ... or its (seat-view) centre this close ahead
    contact_steps: int  # ... or the base advanced over this many steps ...
    contact_advance_m: float  # ... at least this far ...
    contact_still_m: float  # ... while the chair kept its place ahead within this: pushing it
    contact_max_rear_m: float  # ... and its rear (when seen) no farther ahead than this (a noisy
    # estimate that moves with the robot is not a contact)
    lost_m: float  # chair centre farther ahead than this while carrying (turn_and_watch): left behind
    lost_sideways_m: float  # ... or this far to the side (it slipped out between the arms)
    lost_unseen_steps: int  # ... or its seat out of view this many steps running


@dataclass
class Carry:
    speed_m_s: float  # top speed of the base with the chair
    slow_gain_per_s: float  # speed = gain x distance to go, near the target
    min_speed_m_s: float
    method: Literal["turn_and_watch", "keep_heading"]
    # turn_and_watch: turn the base so the chair goes ahead of it, slow down by how far the target
    #   lies off the heading (pushed sideways, the chair is held by one hand only), keep the chair
    #   at its engaged distance, and stop when it tilts or is lost (the fields below);
    # keep_heading (the seed's): the base keeps its heading, drives the chair centre to the target
    #   and watches nothing. The fields from turn_rate_rad_s on serve turn_and_watch only.
    turn_rate_rad_s: float  # base turn rate while the chair is held (a sweep of the hands)
    turn_min_dist_m: float  # no turning within this of the target (its direction gets noisy)
    min_speed_share: float  # sideways slowdown: not below this share of the speed
    keep_contact_gain: float  # per s: how hard the base keeps the chair at its engaged distance
    stop_m: float  # chair centre this close to the target: stop carrying
    max_tilt_rad: float  # perceived seat tilt above this ...
    tilt_steps: int  # ... this many steps running: stop and back off (the chair tips)


@dataclass
class Settle:
    finish: Literal["let_go", "keep_hugging"]  # let go and back off once there, or keep hugging and
    # nudge in place (the seed's)
    back_off_m: float  # how far the base backs out of the hug
    back_off_speed_m_s: float
    back_off_slow_gain_per_s: float
    backed_off_m: float  # within this of the back-off point: done
    still_m: float  # chair estimate moving less than this per step ...
    still_steps: int  # ... this many steps running: the chair is still
    tolerance_m: float  # placed: chair centre within this of the target (the task's is 0.15)
    max_nudges: int  # correction rounds after the first carry


@dataclass
class TreeBudgets:
    see_steps: int
    go_behind_steps: int
    hug_steps: int
    engage_steps: int
    carry_steps: int
    settle_steps: int


@dataclass
class Control:
    yaw_kp: float | None  # base-rotation PID gains; None keeps configs/control_default.yaml's
    yaw_ki: float | None


@dataclass
class PushChairConfig:
    variant: str
    perception: ChairPerceptionParams
    belief: ChairBelief
    go_behind: GoBehind
    hug: HugPosture
    approach: Approach
    carry: Carry
    settle: Settle
    budgets: TreeBudgets
    control: Control

    @classmethod
    def load(cls, variant: str = "default") -> "PushChairConfig":
        return load_policy_variant(cls, "PushChair", variant)
