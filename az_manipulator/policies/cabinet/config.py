"""Typed parameters of the cabinet policies; the packaged ``configs/OpenCabinet{Drawer,Door}/default.yaml``
(and its variants, ``base: default`` + what differs) are their one source: no defaults here, so a
YAML key cannot silently fall back to code. ``Literal`` fields are checked on load (an unknown
value is an error naming the allowed ones)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from az_manipulator.config import load_policy_variant


@dataclass
class HandlePerception:
    min_points: int  # merge handle points until this many ...
    min_steps: int  # ... or this many steps with the handle in view, whichever comes first
    voxel_m: float  # merged points are de-duplicated on this grid
    max_points: int  # cap of the merged cloud (oldest dropped first)
    face_radius_m: float  # link points within this y-z radius of the handle give the front face
    round_ratio: float  # extent ratio below which a handle counts as round (a knob): both grasps
    never_seen_steps: int  # give up looking for the handle after this many steps
    cluster_cell_m: float | None  # handle points on cells this size, 26-connected: a front with two
    # knobs shows two groups, and only the larger is the handle grasped (None: all points, the seed)


@dataclass
class LookParams:
    """Looking again when the handle is too small to estimate (a knob 1.7 m away covers 1-3 pixels)."""
    search: Literal["hold", "approach"]  # hold: wait where the robot stands (the seed); approach: once
    # the wait is over with too few handle points, drive the base closer to the target link
    wait_steps: int  # hold this long before deciding (the handle's merge needs min_steps anyway)
    min_points: int  # fewer merged handle points than this after the wait: go closer
    distance_m: float  # the base stops this far (horizontally) from the target link's centroid
    reached_m: float  # the base counts as there within this
    settle_steps: int  # then merge this many more steps before the handle counts as found


@dataclass
class AntipodalParams:
    """The antipodal grasp sampler (:mod:`.grasp_sampler`) on the merged handle points."""
    min_points: int  # fewer merged handle points: the axis-aligned candidates, labelled fallback(...)
    max_points: int  # the cloud is evenly strided down to this many points (bounds the cost)
    normal_k: int  # neighbours of a point's PCA normal
    orient_k: int  # normals point away from the mean of this many nearest points (the part's core)
    max_neighbour_m: float  # a point whose k-th neighbour is farther has no normal (a stray)
    min_spread_ratio: float  # neighbours spread l1/l2 below this lie on a line (a scan stripe): no normal
    max_variation: float  # surface variation l0/(l0+l1+l2) above this: no normal (an edge, a blob; 1/3 max)
    min_normal_fraction: float  # fewer of the points with a usable normal: the labelled fallback
    friction_cone_rad: float  # the closing line within this of both contact normals (pads on metal: mu ~0.4)
    min_width_m: float  # pairs closer than this are one contact, not two
    max_pairs: int  # pairs tested: all of them up to this many, else this many drawn (seeded)
    seed: int  # of the pair draw: the same cloud gives the same grasps
    max_tilt_rad: float  # the approach may tilt this far from +x to stay square to the closing line
    antipodal_weight_m: float  # score: this many metres for a contact at the cone's edge (0 on the normal)
    knob_cross_weight_m: float  # score: a knob closed along the non-preferred direction (cf. cross_penalty_m)
    no_room_m: float  # score: a hook with no room behind the part
    hidden_contact_m: float  # score: a pair whose far contact is not seen but inferred (a bar's underside)
    max_side_contacts: int  # seen contacts whose hidden opposite is inferred (evenly strided)
    nms_m: float  # a candidate within this (pair middles) ...
    nms_rad: float  # ... and this closing-axis angle of a better one is the same grasp: dropped
    sticky_m: float | None  # an attempt keeps to the candidate nearest the one it chose (pair middles
    # within this, closing axes within nms_rad) while the growing cloud re-ranks them; None: by rank


@dataclass
class ClearanceParams:
    """The hand-fits test of the grasp candidates (:mod:`.clearance`)."""
    check: bool  # rank candidates whose hand would sit in seen geometry last (the seed has no such test)
    radius_m: float  # obstacle points are gathered within this of the handle (per axis)
    voxel_m: float  # ... merged over the steps before the grasp on this grid
    max_kept: int  # ... at most this many (the newest)
    margin_m: float  # the hand's boxes grown by this (the estimate's noise, the approach's wobble)
    max_points: int  # more obstacle points than this inside the hand: the candidate is blocked
    penalty_m: float  # a blocked candidate ranks as if this far from the handle's centre


@dataclass
class GraspParams:
    sampler: Literal["axis_aligned", "antipodal"]  # axis_aligned: centres along the handle's y or z
    # axis, closing across it (the seed's); antipodal: point pairs on the handle's own surface
    antipodal: AntipodalParams
    clearance: ClearanceParams
    style: Literal["hook", "pinch"]  # "hook": finger pads behind the bar/knob, pulling presses it on them (default);
    # "pinch": pads on the part's middle, friction holds it (an antipodal grasp, the seed's)
    hook_behind_m: float  # hook: TCP this far behind the part's rear (pads reach 9 mm palm-wards)
    depth_m: float  # pinch: TCP this far behind the middle of the part it closes on
    face_clearance_m: float  # either: the TCP stays this far in front of the door/drawer face
    # (the fingertips reach 9.5 mm past the TCP)
    preshape_margin_m: float | None  # reaching a grasp, the fingers open to the part's seen width across
    # their closing line plus this much a side, not fully (None: fully open, the seed's)
    grip_standoff_m: float | None  # handle points this far off the face are the grip; where they are
    # a shorter stretch than the whole handle (a grip on a flush mount plate), grasps lie on them (None: off)
    pregrasp_m: float  # pre-grasp pose: this far back along the approach axis
    along_step_m: float  # candidate grasp centres spaced this far along the handle
    along_fraction: float  # ... within this fraction of the handle's half-length of its centre
    max_opening_m: float  # widest object the fingers take (Panda: 0.08)
    slab_m: float  # points within this distance of a candidate centre decide its width
    width_trim_pct: float  # the part fits the fingers if its span from this percentile to 100 minus
    # it does (strays of a cloud merged from several viewpoints left out; 0: the full span, the seed)
    cross_penalty_m: float  # score penalty (as if this far from the centroid) for closing along the long axis
    knob_closing: Literal["horizontal", "vertical"]  # which way the fingers close on a knob first
    max_candidates: int


@dataclass
class MotionParams:
    pos_tol_m: float  # IK position tolerance of gripper targets
    rot_tol_rad: float  # IK rotation tolerance
    reached_pos_m: float  # a pose counts as reached within this TCP error ...
    reached_rot_rad: float  # ... and this rotation error
    replan_rot_rad: float  # the pre-grasp plan is made again once its grasp turned this much (0: only on a move)
    grasp_max_off_line_m: float  # a grasp whose TCP strays this far off its straight approach fails at once (0: off)
    grasp_pos_tol_m: float  # the grasp pose itself: IK position tolerance and "reached"
    approach_speed_m_s: float  # pre-grasp -> grasp, along the approach axis
    grasp_arm_only: bool  # pre-grasp -> grasp with base and height frozen
    yaw_free: bool  # the IK may turn the base (else it keeps its start heading)
    settled_speed_m_s: float  # the fingers close only once the TCP moves slower than this
    blocked_steps: int  # grasp: a TCP still (under blocked_speed_m_s) this many steps within reached_pos_m of
    # the grasp pose is blocked there (the palm on a deep grip's front): close now, not at the budget (0: off)
    blocked_speed_m_s: float
    pregrasp_stall_steps: int  # pre-grasp: a TCP still (under blocked_speed_m_s) this many steps short of the pose
    # has stalled: the arm is planned again from where the base stands; stalled again, the attempt fails (0: off)
    close_steps: int  # steps the fingers get to close
    unjam_m: float  # fingers that have not started closing two steps after the command are stuck
    # on the front (a real front is rarely flat round its handle): the hand backs off along its
    # approach, unjam_step_m a step, at most this far, until they move (0: never, the seed's)
    unjam_step_m: float
    unjam_dragging: bool  # and so are fingers stopped or creeping shut well wider than the handle once
    # close_steps are over (their tips drag on the front: a real microwave's closed 80 -> 68 mm in 9
    # steps on an 18 mm handle, and the swing set off without it)
    release_steps: int  # steps the fingers get to open
    min_hold_width_m: float  # pinch: finger opening above this after closing = something is held
    backoff_m: float  # after releasing, the TCP retreats this far along -approach
    cartesian_speed_m_s: float  # going round a door's edge: the TCP moves at most this fast ...
    cartesian_turn_rad_s: float  # ... and turns at most this fast


@dataclass
class DrawerParams:
    pull: Literal["base", "whole_body"]  # base: drive the base back, arm frozen (the seed's);
    # whole_body: the TCP follows a line target, the whole-body IK moves base and arm
    pull_speed_m_s: float  # how fast the pull target moves
    lead_m: float  # the pull target stays at most this far ahead of the measured opening
    min_open_m: float  # "open" needs at least this measured opening ...
    stall_steps: int  # ... and the opening grown by less than stall_m over this many steps
    stall_m: float
    max_travel_m: float  # stop pulling after this much commanded travel (no drawer is deeper)
    pinch_pull: bool  # a pinched handle (fingers stopped on a bar) is pulled gently (the seed: no)
    pinch_speed_m_s: float  # ... this fast (the same lead: a shorter one pulls too weakly to start
    # a stiff drawer)
    pinch_stall_m: float  # ... and stalls below this growth over stall_steps
    slip_check: bool  # fail the pull (-> next grasp) when the hand no longer takes the drawer along
    slip_m: float  # ... i.e. the TCP travelled this much farther than the drawer front


@dataclass
class DoorParams:
    swing: Literal["base", "arc"]  # base: drive the base diagonally, arm frozen, then let go and pry
    # (the seed's tree); arc: the gripper is led round the hinge until open
    panel_thickness_m: float  # hinge line = this far behind the door's front face
    hinges: Literal["vertical", "any"]  # vertical: hinged at a side edge (the seed's assumption); any:
    # also at the bottom or the top edge, read from where the handle sits on the panel
    hinge_centred_max: float  # any: the handle's offset from the panel's middle across its width,
    # as a fraction of the half-width, below this ...
    hinge_edge_min: float  # ... and its offset up or down above this: a horizontal hinge, at the far edge
    goal_rad: float  # open to at least this angle (the largest range is 2.1 rad; success needs 90 %)
    min_open_rad: float  # a stalled door counts as at its limit only beyond this angle
    stall_steps: int
    stall_rad: float
    max_step_rad: float  # a door angle read this much off the last one in one step is a misreading
    # (a flap's panel seen edge-on): skipped, one step at a time (a second such reading is taken)
    slip_m: float  # the hand went this much farther round (arc length) than the door: lost it
    # grasp-and-open phase
    pull_speed_rad_s: float  # arc: commanded angle rate; swing base: unused
    lead_rad: float  # arc target at most this far ahead of the measured angle
    pinch_speed_rad_s: float  # a pinched handle (fingers stopped on it, not a knob) holds by friction
    pinch_lead_rad: float  # only (~6 N squeeze a finger): a slower, shorter lead, and the hand's
    # orientation follows the door instead of leading it (twisting a plate pries the fingers open)
    pinch_pace: Literal["angular", "handle"]  # angular: a pinch turns the door at pinch_speed_rad_s;
    # handle: or faster, as fast as moves its handle at pinch_speed_m_s (a narrow door: a 25 cm
    # refrigerator door turns ~0.7 rad/s), never faster than pull_speed_rad_s
    pinch_speed_m_s: float  # handle: the handle's speed along its arc (the lead: the same in time)
    pinch_wide_rate_per_m: float  # handle: and at least this x the radius (rad/s per m): the
    # joint damping's pull on the handle falls as 1/radius, so a wide door's pinch holds a faster
    # turn, and a door to pi needs it (0: off)
    pinch_full_width_m: float  # a pinch's squeeze grows with the width it closes on (each finger drive
    # pushes ~k x its opening: ~5 N on a 10 mm bar): a part the fingers hold narrower than this turns
    # the door proportionally slower (0: off)
    weak_pinch_to_push: bool  # a pinch slowed by its squeeze below push_pace_rad_s lets go once the door
    push_pace_rad_s: float  # is ajar for the push: what a push averages, its way round the edge included
    lever_weight: float  # door grasp candidates rank this much (m of score per m) better the farther
    # they sit from the hinge: the pull a turn costs falls as 1 / radius (0: off)
    finger_slip: bool  # a pinch whose fingers closed past where they stopped has slipped (fail at
    # once, not when the hand is slip_m ahead: the door has stopped by then)
    wedge_open_m: float  # a door hinged at its bottom edge: the closed fingers forced this far open past
    # their narrowest in the swing: the handle is working in between them (let go before it traps the
    # hand; gravity opens such a door further; 0: off) ...
    wedge_min_rad: float  # ... once it stands this far open (before that its weight may not carry it on)
    lift_at_pinch_pace: bool  # a door hinged at its top edge turns at a pinch's pace and lead however it
    # is held: its weight and the joint's damping hang on the grip, and the full lead pulled a knob out
    # of the fingers before its stop
    hold_lifted: bool  # once open, a door hinged at its top edge is held where the robot stands, the
    # fingers shut (let go, it falls shut; the last target, ahead of the door, would pull into its stop)
    unseen_from_hand: bool  # the swing: a door not read this step (out of view) is where the hand
    # holding it says, not where it was last read (kept, the last reading read as a stall)
    arc_yaw_free: bool  # the IK may turn the base while the hand swings round (a 110 deg arc needs it)
    limit_needs_grip: bool  # a stall is the door's limit only while the hand is not slip_m / 2 ahead
    # of the door (running on beyond it: the grip is going, the door stopped because it was let go)
    arc_arm_only_rad: float  # arc: the arm alone swings the door up to this angle (the whole-body IK
    # moved the base 10 cm sideways in the first 8 steps of a refrigerator's swing and pulled the
    # pinch off its handle); after an arm-only IK failure, or beyond it, the whole body (0: always)
    weak_pinch_arm_only: bool  # arc: a pinch too weak to swing the door itself (weak_pinch_to_push: handed to
    # the push once ajar) cracks it with the arm alone (the base's start jolted thin bars out of the fingers)
    limit_needs_reach: bool  # arc swing and push: a stall is the door's limit only while the last IK
    # solve reached the led target (a robot stuck at an unreachable target stalls the door too)
    base_speed_m_s: float  # swing/push base: drive speed
    diagonal_rad: float  # swing base: drive direction, this far from straight back (-x), away from the hinge
    pull_until_rad: float  # swing base: switch to prying beyond this angle
    max_pull_steps: int  # step budget of the grasp-and-open phase
    # pry / push phase (after letting go)
    push_min_rad: float  # the hand fits behind the door's free edge beyond this angle ...
    push_min_gap_m: float  # ... or once the free edge stands this far out of the closed front (a wide
    # door's gap opens at a smaller angle; 0: the angle alone)
    push_inset_m: float  # push this far in from the free edge ...
    push_min_radius_fraction: float  # ... but no nearer the hinge than this fraction of the door's width
    push_offset_m: float  # TCP this far off the door's back face
    push_out_m: float  # go round: first this far beyond the free edge (radially)
    push_speed_rad_s: float
    push_lead_rad: float
    push_lead_m: float  # arc: the push's lead at least this arc length at the contact point (the hand
    # presses only as hard as it lags its target: a narrow door's lead in radians is a short way)
    push: Literal["base", "arc"]  # base: the base drives along the arc's tangent, arm frozen (the seed's
    # pry); arc: the hand follows an arc about the hinge
    max_push_steps: int
    # an edge grip (after letting go of a door just ajar): the fingers either side of the free edge
    edge_grip: bool  # a door ajar less than push_min_rad is taken by its free edge: the fingers either
    # side of the panel, so the pull presses the panel on the rear finger (no friction needed)
    edge_min_gap_m: float  # ... once the free edge stands this far out of the closed front (width x
    # sin angle): the rear finger (15 mm thick) passes in front of what lies behind the closed door
    edge_max_rad: float  # the edge grip is tried below this door angle (beyond it, the push from behind)
    edge_depth_m: float  # TCP this far in from the free edge, along the panel
    edge_pregrasp_m: float  # the pre-grasp this far beyond the grasp, along the panel (a handle's 10 cm
    # left the arm, reaching out sideways and pointing back along the panel, no posture)
    edge_front_m: float  # on the way, first this far in front of the door's front (the open rear
    # finger reaches 55 mm across the closing line)
    edge_lead_rad: float  # the swing on the edge: the target this far ahead of the hand (a hook: the
    # rear finger's drive gives way ~3 cm before its joint limit holds)
    thin_pinch_m: float  # a pinch narrower than this (its finger drives squeeze ~1000 N/m x half the
    # width) only cracks the door open: to crack_gap_m, the arm alone, then the edge grip takes it
    crack_gap_m: float  # the free edge this far out: let go (a margin over edge_min_gap_m)
    crack_speed_rad_s: float  # the crack's angle rate at most


@dataclass
class TreeParams:
    find_handle_steps: int  # budget: see the handle well enough
    pregrasp_steps: int
    grasp_steps: int
    pull_steps: int  # drawer: budget of the pull
    max_attempts: int  # grasp attempts in all (RetryWithNextGrasp)
    retry_whole_task: bool  # after every attempt failed, start over (uses the whole episode)
    release_at_end: bool  # once open, let go and back off (else keep holding, fingers closed ...)
    hold_where_it_is: bool  # ... the joints where they are (else where last sent: a target led ahead of
    # a door pushes or pulls on after it is open)


@dataclass
class CabinetPolicyConfig:
    variant: str
    handle: HandlePerception
    look: LookParams
    grasp: GraspParams
    motion: MotionParams
    tree: TreeParams
    drawer: DrawerParams | None = None
    door: DoorParams | None = None

    @classmethod
    def load(cls, task: str, variant: str = "default") -> "CabinetPolicyConfig":
        cfg = load_policy_variant(cls, task, variant)
        need = "drawer" if task == "OpenCabinetDrawer" else "door"
        if getattr(cfg, need) is None:
            raise ValueError(f"{task} policy variant {variant!r} lacks the {need!r} section")
        return cfg
