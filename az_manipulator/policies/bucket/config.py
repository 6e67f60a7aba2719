"""Typed parameters of the MoveBucket policy; ``configs/MoveBucket/default.yaml`` (and the
variants over it) are their one source (no defaults here, so a YAML key cannot silently fall back
to code). ``decision.hold`` (a ``Literal``) chooses the tree's branches when it is built.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from az_manipulator.config import load_policy_variant


@dataclass(frozen=True)
class BucketPerceptionParams:
    min_z_m: float  # bucket points: above the target platform's top (z = 0.1 m) and this margin
    max_z_m: float
    max_range_m: float  # ... and within this of the base on each axis
    cluster_cell_m: float  # connected-component grid that isolates the bucket
    min_points: int
    outer_face_band_m: float  # points within this outside-or-inside of the rim's outer radius: its outer face
    lip_max_depth_m: float  # the lip's underside is searched at most this far below the rim
    clutter_sectors: int  # directions round the rim for the handle clutter
    clutter_radial_m: float  # finger region: this far inside and outside the rim ...
    clutter_below_m: float  # ... from this far below the rim top ...
    clutter_above_m: float  # ... to this far above it
    rim_face_tol_m: float  # points this close to the rim's top face (or on the wall below it) are rim
    rim_min_sectors: int  # the rim slice must cover this many of 12 directions round the bucket (a
    # ring, not a handle's grip standing over it); 0: the seed's highest full slice
    upright_max_centre_share: float  # upright: the rim is a ring and at most this share of its band's
    # points lie within half its radius of its centre (an open top is hollow; the top of a bucket
    # on its side is a filled strip)


@dataclass
class BucketBelief:
    smoothing: float  # new estimate weight in the running mean
    gate_m: float  # an estimate this far from the belief means the bucket is elsewhere now
    # What a held bucket's rim is predicted from: "height_actuator" (the seed's: the rim rises with
    # the body) or "hands" (the TCPs' mean height: under a heavy bucket the arms sag and catch up
    # later, which the actuator reading takes for a slip).
    held_reference: Literal["height_actuator", "hands"]


@dataclass
class Decision:
    hold: Literal["hug_all", "grasp_thin_rims"]  # hug_all: every bucket is hugged; grasp_thin_rims
    # (the seed's): thin rims (the perception's verdict) are grasped, thick ones hugged


@dataclass
class HugParams:
    """Both hands horizontal, pointing at the bucket from its two sides, under the lip."""
    hold_distance_m: float  # bucket centre this far ahead of the base centre
    below_lip_m: float  # TCP this far under the lip's underside (no lip seen: under the rim top)
    lip_default_m: float  # lip height assumed when its underside is not seen
    pre_clearance_m: float  # pre-hug: TCP this far outside the rim's outer radius
    wall_thickness_m: float  # the wall's outer face is this far outside the rim's inner radius
    squeeze_m: float  # hug: TCP this far inside the wall (the arms press, the hands stop at it)
    squeeze_steps: int  # steps the squeeze gets before lifting
    pos_tol_m: float
    rot_tol_rad: float


@dataclass
class GraspParams:
    """Both grippers pointing down, straddling the rim on opposite sides, closing radially."""
    hold_distance_m: float
    depth_m: float  # TCP this far below the rim top (the finger pads reach ~1 cm past the TCP)
    radial_offset_m: float  # TCP this far outside the rim's middle (the inner finger clears the handle)
    pre_height_m: float  # pre-grasp: TCP this far above the rim top
    close_steps: int
    clutter_per_point: float  # cost of one handle point in a grasp sector ...
    turn_per_rad: float  # ... against one radian of base turn the pair needs
    pos_tol_m: float
    rot_tol_rad: float


@dataclass
class ReachParams:
    seed_height_m: float  # the IK starts from the start arm pose at this body height (hands low)
    base_m: float  # pre-pose reached: base within this of its target ...
    yaw_rad: float  # ... heading within this ...
    height_m: float  # ... height actuator within this ...
    arm_rad: float  # ... and every arm joint within this
    close_at_rad: float  # grasp: the fingers close once the arm joints are this close to the grasp pose


@dataclass
class LiftParams:
    height_m: float  # lift the bucket by this much (its bottom clears the 0.1 m platform)
    reached_m: float  # height actuator within this of its target: lifted
    slip_m: float  # rim seen this far below where the hands hold it: the bucket slipped ...
    slip_top_m: float | None  # ... if the top of its points (perception.TOP_PERCENTILE) went this far down
    # with it (one view can misread the rim; a slipping bucket takes its top along). None: the rim alone


@dataclass
class CarryParams:
    speed_m_s: float
    slow_gain_per_s: float
    min_speed_m_s: float
    stop_m: float  # bucket centre this close to the target: set it down


@dataclass
class SetDownParams:
    clearance_m: float  # lower until the bucket's bottom is this far above the platform top
    reached_m: float
    settle_steps: int  # steps holding still at the bottom, beyond the first, before letting go


@dataclass
class ReleaseParams:
    open_steps: int  # steps the hands get to open (fingers, or hug arms moving out)
    raise_m: float  # grasp: the hands rise this far above the rim before backing off
    back_off_m: float
    back_off_speed_m_s: float
    back_off_slow_gain_per_s: float
    reached_m: float
    open_arm_rad: float  # hug: arm joints within this of the pre-hug spacing: let go
    hug_retreat: Literal["joints", "straight"]  # hug: let go to the pre-hug joints (the right hand swept
    # the wall on a real bucket and dragged it 4 cm), or each hand straight out from the wall first
    retreat_clear_m: float  # straight: the hands this far off the wall (beyond undoing the squeeze)


@dataclass
class DoneParams:
    tolerance_m: float  # delivered: bucket centre within this of the target (the task's is 0.3)
    on_platform_tol_m: float  # ... and its rim this close to where it stands on the platform
    upright_views: int  # ... and seen upright in one of this many latest estimates (a bucket on its
    # side can show its top at the standing rim's height; 0: not asked, the seed's)
    max_attempts: int
    upright_radius_tol: float | None = None  # upright also needs the rim's radius within this share of
    # the first upright rim's (None: the ring test alone)


@dataclass
class TreeBudgets:
    see_steps: int
    reach_steps: int
    hold_steps: int
    lift_steps: int
    carry_steps: int
    set_down_steps: int
    release_steps: int


@dataclass
class Control:
    yaw_kp: float | None  # base-rotation PID gains; None keeps configs/control_default.yaml's
    yaw_ki: float | None


@dataclass
class MoveBucketConfig:
    variant: str
    perception: BucketPerceptionParams
    belief: BucketBelief
    decision: Decision
    hug: HugParams
    grasp: GraspParams
    reach: ReachParams
    lift: LiftParams
    carry: CarryParams
    set_down: SetDownParams
    release: ReleaseParams
    done: DoneParams
    budgets: TreeBudgets
    control: Control

    @classmethod
    def load(cls, variant: str = "default") -> "MoveBucketConfig":
        cfg = load_policy_variant(cls, "MoveBucket", variant)
        if cfg.done.upright_views > 0 and cfg.perception.rim_min_sectors <= 0:
            raise ValueError(f"MoveBucket variant {variant!r}: done.upright_views = {cfg.done.upright_views} needs "
                             f"the ring test (perception.rim_min_sectors > 0, got {cfg.perception.rim_min_sectors}); "
                             "set upright_views: 0 to check height and place only")
        return cfg
