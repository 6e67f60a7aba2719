"""One belief about the bucket, kept across steps (the bucket policy's one stateful piece of
perception).

Free, the bucket stands still: estimates are averaged into the belief. Held, it moves with the
robot: its centre is kept in the robot frame and its rim height relative to a lift reference
(the height actuator, or the hands' height: the policy says which), so a step with the rim hidden (by the arms, or sliding out of view) still has a guess;
and each fresh rim estimate is compared with that guess: a rim well below where the hands hold it
means the bucket slipped (``drop_m``).
"""
from __future__ import annotations

import numpy as np

from az_manipulator.planar import to_robot, to_world
from az_manipulator.policies.bucket.perception import BucketView
from az_manipulator.robot_geometry import HEIGHT


class BucketTracker:
    def __init__(self, smoothing: float, gate_m: float, upright_radius_tol: float | None = None):
        """``upright_radius_tol``: an estimate is upright only with its rim's radius within this share
        of the first upright one's (the bucket starts standing; None: the ring test alone)."""
        self.smoothing, self.gate_m, self.upright_radius_tol = smoothing, gate_m, upright_radius_tol
        self.standing_radius_m: float | None = None  # the rim's radius in the first upright estimate
        self.view: BucketView | None = None  # the belief (a BucketView with smoothed numbers)
        self.last: BucketView | None = None  # this step's raw estimate
        self.held = False
        self._rel_xy: np.ndarray | None = None
        self._rel_z = float("nan")
        self.drop_m = 0.0  # held: how far the seen rim is below where the hands hold it
        self.top_drop_m = float("nan")  # held: how far the seen top is below where it was at the hold
        self._rel_top = float("nan")
        self._top_seen = float("nan")  # the last fresh estimate's top
        self.graspable_votes: list[bool] = []
        self.upright_history: list[bool] = []  # per seen estimate: did it stand upright

    @property
    def seen(self) -> bool:
        return self.view is not None

    @property
    def centre(self) -> np.ndarray | None:
        return None if self.view is None else self.view.centre_xy

    @property
    def rim_z(self) -> float:
        return float("nan") if self.view is None else self.view.rim_z

    def graspable(self) -> bool:
        """The majority verdict of the estimates seen so far (one glimpse can be wrong)."""
        return bool(self.graspable_votes) and 2 * sum(self.graspable_votes) > len(self.graspable_votes)

    def upright_seen(self, last_n: int) -> bool:
        """One of the last ``last_n`` estimates saw the bucket upright (one view can miss it)."""
        return any(self.upright_history[-last_n:])

    def hold(self, q: np.ndarray, lift_z: float | None = None) -> None:
        """The hands hold the bucket from now on; ``lift_z``: the lift reference's height (default:
        the height actuator)."""
        self.held = True
        self.drop_m, self.top_drop_m = 0.0, float("nan")
        if self.view is not None:
            self._rel_xy = to_robot(q, self.view.centre_xy)
            self._rel_z = self.view.rim_z - self._lift_z(q, lift_z)
            self._rel_top = self._top_seen - self._lift_z(q, lift_z)

    def dropped_by(self, rim_m: float, top_m: float | None = None) -> bool:
        """Held, and the last fresh estimate saw the rim more than ``rim_m`` below where the hands
        hold it (:attr:`drop_m`); with ``top_m``, the top of the bucket's points more than ``top_m``
        below where it was at the hold as well (:attr:`top_drop_m`; unknown, it does not count
        against a slip)."""
        top = self.top_drop_m
        return self.held and self.drop_m > rim_m and (top_m is None or not np.isfinite(top) or top > top_m)

    def let_go(self) -> None:
        self.held = False
        self._rel_xy, self._rel_z, self.drop_m = None, float("nan"), 0.0
        self.top_drop_m, self._rel_top = float("nan"), float("nan")

    @staticmethod
    def _lift_z(q: np.ndarray, lift_z: float | None) -> float:
        return float(q[HEIGHT]) if lift_z is None else float(lift_z)

    def update(self, view: BucketView, q: np.ndarray, lift_z: float | None = None) -> None:
        self.last = view if view.seen else None
        if view.seen:
            self.upright_history.append(self._upright(view))
            self._top_seen = view.top_z
        if self.held and self._rel_xy is not None:
            predicted = self._replace(self.view, to_world(q, self._rel_xy), self._rel_z + self._lift_z(q, lift_z))
            if view.seen:
                self.drop_m = float(predicted.rim_z - view.rim_z)
                self.top_drop_m = float(self._rel_top + self._lift_z(q, lift_z) - view.top_z)
                close = np.linalg.norm(view.centre_xy - predicted.centre_xy) < self.gate_m
                if close and abs(self.drop_m) < self.gate_m:
                    predicted = self._blend(predicted, view)
                    self._rel_xy = to_robot(q, predicted.centre_xy)
            self.view = predicted
            return
        if not view.seen:
            return
        self.graspable_votes.append(view.graspable)
        if self.view is None or np.linalg.norm(view.centre_xy - self.view.centre_xy) > self.gate_m:
            self.view = view  # first sight, or the bucket is somewhere else now (it fell, it was set down)
        else:
            self.view = self._blend(self.view, view)

    def _upright(self, view: BucketView) -> bool:
        """The perception's ring test, and (with ``upright_radius_tol``) the rim's radius that of the
        standing bucket: a bucket on its side can pass the ring test, its fitted rim half as wide.
        The first upright estimate gives the standing radius."""
        radius = 0.5 * (view.inner_radius_m + view.outer_radius_m)
        if view.upright and self.standing_radius_m is None and np.isfinite(radius):
            self.standing_radius_m = radius
        tol, r0 = self.upright_radius_tol, self.standing_radius_m
        return view.upright and (tol is None or r0 is None or abs(radius - r0) <= tol * r0)

    def _blend(self, old: BucketView, new: BucketView) -> BucketView:
        a = self.smoothing
        mix = lambda x, y: y if not np.isfinite(x) else (x if not np.isfinite(y) else (1 - a) * x + a * y)  # noqa: E731
        return BucketView(True, (1 - a) * old.centre_xy + a * new.centre_xy, mix(old.rim_z, new.rim_z),
                          mix(old.inner_radius_m, new.inner_radius_m), mix(old.outer_radius_m, new.outer_radius_m),
                          mix(old.thickness_m, new.thickness_m), new.graspable, mix(old.lip_bottom_m, new.lip_bottom_m),
                          new.sector_angles, new.handle_clutter, new.n_points)

    @staticmethod
    def _replace(view: BucketView, centre_xy, rim_z) -> BucketView:
        return BucketView(True, np.asarray(centre_xy, float), float(rim_z), view.inner_radius_m, view.outer_radius_m,
                          view.thickness_m, view.graspable, view.lip_bottom_m, view.sector_angles, view.handle_clutter,
                          view.n_points)
