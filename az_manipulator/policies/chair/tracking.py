"""One belief about the chair's position, kept across steps (the one stateful piece of the chair
policy's perception, explicit as the design asks).

Per-step estimates (:mod:`az_manipulator.policies.chair.perception`) are noisy and sometimes
wrong (a seat glimpsed over the backrest from far away, a PCA axis flipped). The belief
- prefers the seat view (accurate, but only seen from close, above the chair: while hugging it
  and right after letting go), else the backrest PCA (seen from behind; biased along the front
  axis by the backrest's lean);
- while the chair stands free, takes a seat view only if the backrest PCA roughly agrees (from
  behind, parts of the backrest can pass for a seat);
- rejects an estimate far from the belief (``gate_m``), unless several in a row agree on a new
  place, which means the belief was the wrong one;
- while the chair is hugged, moves with the robot (it is kept in the robot's frame), so a step
  without any estimate still has a good guess.
"""
from __future__ import annotations

from collections import deque

import numpy as np

from az_manipulator.planar import to_robot, to_world
from az_manipulator.policies.chair.config import ChairBelief
from az_manipulator.policies.chair.perception import ChairView

PREFERENCE = ("seat", "frame")


class ChairTracker:
    def __init__(self, cfg: ChairBelief, still_steps: int):
        self.cfg = cfg
        self.centre: np.ndarray | None = None  # world xy
        self.front_yaw = float("nan")
        self.centre_in_robot: np.ndarray | None = None  # while held
        self.held = False
        self.misses = 0
        self.source = ""
        self.tilt_rad = float("nan")
        self.steps_since_seen = 0
        self.steps_without_seat = 0  # consecutive steps with no seat view
        self._recent: deque = deque(maxlen=still_steps + 1)

    @property
    def seen(self) -> bool:
        return self.centre is not None

    def hold(self, q: np.ndarray) -> None:
        """The robot has the chair between its arms: from now on the chair moves with it."""
        self.held = True
        self.steps_without_seat = 0
        if self.centre is not None:
            self.centre_in_robot = to_robot(q, self.centre)

    def let_go(self) -> None:
        self.held = False
        self.centre_in_robot = None

    def predicted(self, q: np.ndarray) -> np.ndarray | None:
        if self.held and self.centre_in_robot is not None:
            return to_world(q, self.centre_in_robot)
        return self.centre

    def update(self, views: dict[str, ChairView], q: np.ndarray) -> None:
        prior = self.predicted(q)
        seat = views.get("seat")
        self.steps_without_seat = 0 if seat is not None and seat.seen else self.steps_without_seat + 1
        view = self._pick(views)
        self.tilt_rad = views["seat"].tilt_rad if "seat" in views and views["seat"].seen else float("nan")
        if view is None:
            self.steps_since_seen += 1
            self._set(prior, q)
            self._recent.append(None)
            return
        self.steps_since_seen = 0
        est = np.asarray(view.centre_xy, float)
        if prior is not None and np.linalg.norm(est - prior) > self.cfg.gate_m:
            self.misses += 1
            if self.misses < self.cfg.reset_after_misses:
                self._set(prior, q)
                self._recent.append(None)
                return
            prior = None  # several disagreeing in a row: the belief was wrong
        self.misses = 0
        a = self.cfg.smoothing
        new = est if prior is None else (1 - a) * prior + a * est
        self.front_yaw = view.front_yaw
        self.source = view.source
        self._set(new, q)
        self._recent.append(est)

    def _pick(self, views: dict[str, ChairView]) -> ChairView | None:
        usable = {n: v for n, v in views.items() if n in self.cfg.sources and v.seen}
        seat, frame = usable.get("seat"), usable.get("frame")
        if seat is not None and frame is not None and not self.held and \
                np.linalg.norm(seat.centre_xy - frame.centre_xy) > self.cfg.seat_frame_agree_m:
            del usable["seat"]  # free and seen from behind, a "seat" that disagrees is a glimpse of something else
        for name in PREFERENCE:
            if name in usable:
                return usable[name]
        return None

    def _set(self, centre: np.ndarray | None, q: np.ndarray) -> None:
        self.centre = None if centre is None else np.asarray(centre, float)
        if self.held and self.centre is not None:
            self.centre_in_robot = to_robot(q, self.centre)

    def still(self, max_step_m: float) -> bool:
        """Estimates of the last ``still_steps`` steps all present and moving less than
        ``max_step_m`` per step: the chair has come to rest."""
        if len(self._recent) < self._recent.maxlen or any(c is None for c in self._recent):
            return False
        pts = np.array(self._recent)
        return bool(np.all(np.linalg.norm(np.diff(pts, axis=0), axis=1) < max_step_m))
