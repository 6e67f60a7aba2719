"""PushChair oracle: the PushChair policy's own tree and motions, fed the simulator's truth
instead of the camera cloud. The chair's root position, the way its seat faces and the seat's tilt (what
the policy measures: the top face) are read from the simulator; its points are samples of its collision surfaces at their current poses
(an occlusion-free, noise-free "cloud"). What it leaves to the policy's code is control: it shows
the task can be solved through the normal action, and, against the policy, what perception costs.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from az_manipulator.config import load_yaml
from az_manipulator.planar import to_robot
from az_manipulator.policies.chair.config import PushChairConfig
from az_manipulator.policies.chair.perception import ChairView, _near_and_rear
from az_manipulator.policies.chair.policy import PushChairPolicy

from ..tasks.base import link_pose
from ..tasks.push_chair import tilt_of
from .surface import PerfectViewOracle


def oracle_config(name: str = "oracle_chair") -> PushChairConfig:
    """The policy variant ``base_variant`` of ``configs/<name>.yaml`` with its ``overrides``."""
    data = load_yaml(name)
    cfg = PushChairConfig.load(data["base_variant"])
    for section, fields in (data.get("overrides") or {}).items():
        if not hasattr(cfg, section):
            raise ValueError(f"{name}: no section {section!r} in the PushChair config")
        cfg = dataclasses.replace(cfg, **{section: dataclasses.replace(getattr(cfg, section), **fields)})
    return cfg


class ChairOracle(PerfectViewOracle, PushChairPolicy):
    """``ChairOracle("PushChair-v0")``; the evaluator calls ``bind_env(env.unwrapped)`` after
    each reset. State-only observations are enough. ``config`` names an oracle config file."""

    OBJECT_ATTR = "chair"

    def __init__(self, env_name: str = "PushChair-v0", config=None):
        super().__init__(env_name, oracle_config(config or "oracle_chair"))

    def perceive(self, obs: dict, q: np.ndarray) -> None:
        points = self.object_surface()
        pose = self.env.chair_pose()
        centre = np.asarray(pose.p[:2], float)
        near = _near_and_rear(points, q)
        truth = dict(centre_xy=centre, front_yaw=float(self.env.chair_front_yaw()), tilt_rad=tilt_of(link_pose(self.env.seat_link)),
                     n_points=len(points), **near)
        views = {"seat": ChairView(True, source="seat", **truth), "frame": ChairView(True, source="frame", **truth)}
        self.tracker.update(views, q)
        self.board.update(q=q, chair_points=len(points), chair_half_width_m=self._half_width_in_sweep(points, q),
                          seat_ahead_m=float(to_robot(q, centre)[0]), chair_nearest_m=near["nearest_m"],
                          chair_rear_ahead_m=near["rear_ahead_m"], chair_centre=self.tracker.centre)
