"""The MoveBucket episode's state: one object on the board (``EPISODE_KEY``), made new at each
reset. Per-step features (``q``, ``rim_seen``, ``bucket_centre``) are board keys written by
perception; what lasts across steps is here."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from az_manipulator.policies.bucket.tracking import BucketTracker
from az_manipulator.policies.dual_arm import DualArmEpisode


@dataclass
class HoldPlan:
    """One attempt's hold, planned when its plan leaf starts (all joint vectors in action order)."""
    kind: Literal["hug", "grasp"] | None = None  # None: nothing planned (yet, or the plan failed)
    pre: np.ndarray | None = None  # the pre-pose: hands beside (hug) or above (grasp) where they hold
    hold: np.ndarray | None = None  # the holding pose
    fingers: str = "close"  # "open" | "close": what the fingers are told now
    release_arms: np.ndarray | None = None  # hug: both arms' joints (BOTH_ARMS) to let go to
    lift_from: float | None = None  # height actuator when the hold was taken (m)


@dataclass
class BucketEpisode(DualArmEpisode):
    tracker: BucketTracker | None = None  # the belief about the bucket (world frame)
    plan: HoldPlan = field(default_factory=HoldPlan)
    standing_height_m: float | None = None  # rim height above the bucket's bottom: its first rim
    # height seen (it starts on the floor)

    def fingers(self) -> dict:
        return {"right": self.plan.fingers, "left": self.plan.fingers}
