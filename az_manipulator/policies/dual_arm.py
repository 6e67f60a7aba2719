"""What the two dual-arm policies (PushChair, MoveBucket) share beyond the motion helpers of
:mod:`az_manipulator.policies.chair_bucket_motion`: the cut of the raw cloud to the object, the
leaf-builder base, and the policy base with its failure report.
"""
from __future__ import annotations

import numpy as np

from az_manipulator.behavior.leaves import NEVER, GuardedAction, MotionCommand
from az_manipulator.control.joint_controller import JointController
from az_manipulator.perception.cloud import largest_cluster
from az_manipulator.policies.base import MotionsBase, Policy
from az_manipulator.policies.chair_bucket_motion import arm_joints_only, control_config


# ---------------------------------------------------------------------- perception
def object_points(obs: dict, base_xy: np.ndarray, p) -> np.ndarray:
    """Non-robot points of plausible height near the base, float64 (M, 3).

    ``p`` has ``min_z_m``, ``max_z_m`` and ``max_range_m``. The height test runs first, on all
    points, and drops the floor (and the platform top: most of the cloud); the other tests run
    on what is left. NaN and inf fail one of the comparisons and are dropped."""
    pc = obs["pointcloud"]
    xyz = np.asarray(pc["xyz"])
    if xyz.ndim != 2 or len(xyz) == 0:
        return np.zeros((0, 3))
    z = xyz[:, 2]
    with np.errstate(invalid="ignore"):
        idx = np.flatnonzero((z > p.min_z_m) & (z < p.max_z_m))
        sub = xyz[idx].astype(np.float64)
        keep = (np.abs(sub[:, 0] - base_xy[0]) < p.max_range_m) & (np.abs(sub[:, 1] - base_xy[1]) < p.max_range_m)
    keep &= ~np.asarray(pc["seg"])[idx, 0].astype(bool)
    return sub[keep]


def largest_object(points: np.ndarray, p) -> np.ndarray:
    """The largest grid-connected cluster (``p.cluster_cell_m`` cells) once there are at least
    ``p.min_points`` points; fewer are returned as they are (too few to split)."""
    if len(points) < p.min_points:
        return points
    return points[largest_cluster(points, p.cluster_cell_m)]


# ---------------------------------------------------------------------- leaves
class DualArmMotions(MotionsBase):
    """Leaf builders bound to one policy (its board, tracker and config). Subclasses add the
    task's leaves; the tracker is looked up per call, since ``reset()`` makes a new one."""

    def fingers(self) -> dict:
        """The finger command (side -> "open" | "close") of every joint-target leaf."""
        raise NotImplementedError

    def command(self, source: str, q_target: np.ndarray) -> MotionCommand:
        return MotionCommand(source, (), np.asarray(q_target, float), self.fingers())

    def kp_xy(self) -> float:
        return float(self.p.controller.config.pid.base_translation.kp)

    def kp_yaw(self) -> float:
        return float(self.p.controller.config.pid.base_rotation.kp)

    def keep_target_until(self, name: str, done_fn, budget_steps: int) -> GuardedAction:
        """Hold the last joint target until ``done_fn()`` (or the budget ends)."""
        state = {}

        def start():
            state["q"] = self.held_target()

        return GuardedAction(name, self.board, lambda: self.command(name, state["q"]), done_fn, budget_steps,
                             on_start=start)

    def hold_still(self, name: str = "HoldStill") -> GuardedAction:
        """Keep the last target until the episode ends: a placed object must be left static."""
        return self.keep_target_until(name, lambda: False, NEVER)


# ---------------------------------------------------------------------- policy
class DualArmPolicy(Policy):
    """Base of the dual-arm task policies: the task check, the policy's own base gains, the arm
    mask without fingers, and the failure report after each ``act``.

    Subclasses set ``TASK`` and ``DONE_LEAF`` (the leaf that holds a finished task still) and
    ``DONE_WORD`` (how the report says the task was done)."""

    TASK = ""
    DONE_LEAF = ""
    DONE_WORD = "done"

    def __init__(self, env_name: str, cfg):
        super().__init__(env_name, cfg)
        if self.task != self.TASK:
            raise ValueError(f"{type(self).__name__} drives {self.TASK}, not {env_name!r}")
        self.controller = JointController(self.arms, control_config(self.cfg.control.yaw_kp, self.cfg.control.yaw_ki))
        self.arm_joint_mask = arm_joints_only()

    def report_failure(self) -> str | None:
        """What an episode ending now failed on: the active leaf, and the last failure if any."""
        tip = self.runner.root.tip()
        active = f"{tip.name}: {tip.feedback_message}" if tip is not None and tip.feedback_message else \
            (tip.name if tip is not None else None)
        last = self.runner.last_failure_message
        if tip is not None and tip.name == self.DONE_LEAF:
            return None if last is None else f"{self.DONE_WORD} (earlier: {last})"
        if last is None:
            return f"in {active}"
        return last if tip is not None and tip.name == self.runner.last_failure else f"in {active} after {last}"
