"""The PushChair episode's state: one object on the board (``EPISODE_KEY``), made new at each
reset. Per-step features (``q``, ``chair_half_width_m``, ``seat_ahead_m``, ``chair_nearest_m``,
``chair_rear_ahead_m``, ...) are board keys written by perception; what lasts across steps is here."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from az_manipulator.policies.chair.tracking import ChairTracker
from az_manipulator.policies.dual_arm import DualArmEpisode

FINGERS_CLOSED = {"right": "close", "left": "close"}  # closed fingers: a flat, rigid hand to push with


@dataclass
class ChairEpisode(DualArmEpisode):
    tracker: ChairTracker | None = None  # the belief about the chair (world frame)
    hug_arms: np.ndarray | None = None  # both arms' joints of the current hug's posture (BOTH_ARMS slice)
    hug_lateral_m: float | None = None  # that posture's hand spacing (each side of the robot's x axis)
    engaged_ahead_m: float | None = None  # robot-frame x of the chair centre when it was taken hold of

    def fingers(self) -> dict:
        return dict(FINGERS_CLOSED)
