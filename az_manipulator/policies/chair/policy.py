"""PushChair: hug the chair from behind, carry it to the target, let it come to rest there.

    point cloud -> chair estimates (backrest PCA from behind, seat from above) -> belief
      -> tree -> joint targets (hug posture by dual-arm IK once, base by velocity targets) -> PID

The tree is in :mod:`.tree`, its leaves in :mod:`.behaviours`. Variants are configs
(``configs/PushChair/{default,paper}.yaml``):
- paper: the seed's method. The chair centre is the PCA/bounding-box estimate alone, the base
  keeps its heading while it drives the hugged chair to the target, and it "nudges" by further
  carry rounds while still hugging. The paper's PID gains.
- default: when the target lies well off the line robot -> chair, the robot first circles the
  chair to its far side (GoBehind: pushed sideways by one hand, a chair slips out between the
  arms). The seat seen from above gives the centre while the chair is hugged (the backrest is
  out of view then), the base turns so the chair goes ahead of it, the policy watches the seat's
  tilt and whether the chair is still between the arms, and once there it lets go and backs
  off, so the chair is left static, then re-checks and nudges if needed.

The target position (the origin) is a fact of the task; the chair is perceived. Nothing here
imports the simulator.
"""
from __future__ import annotations

import numpy as np

from az_manipulator.perception.objects import object_cloud
from az_manipulator.planar import to_robot
from az_manipulator.planning.postures import HandPose, PostureSolver, mirrored
from az_manipulator.policies.chair.config import PushChairConfig
from az_manipulator.policies.chair.episode import ChairEpisode
from az_manipulator.policies.chair.perception import frame_estimate, seat_estimate
from az_manipulator.policies.chair.tracking import ChairTracker
from az_manipulator.policies.chair.tree import build_tree
from az_manipulator.policies.dual_arm import DualArmPolicy
from az_manipulator.robot_geometry import BASE_XY


def load_chair_config(config) -> PushChairConfig:
    if isinstance(config, PushChairConfig):
        return config
    return PushChairConfig.load(config or "default")


class PushChairPolicy(DualArmPolicy):
    TASK, DONE_LEAF, DONE_WORD = "PushChair", "HoldPlaced", "placed"

    def __init__(self, env_name: str = "PushChair-v0", config=None):
        self.cfg = load_chair_config(config)
        self.hug_postures: dict[float, np.ndarray] = {}  # hand spacing -> both arms' joints (BOTH_ARMS)
        super().__init__(env_name, self.cfg)
        self.hug_postures = self._solve_hug_postures()

    def _solve_hug_postures(self) -> dict[float, np.ndarray]:
        """Arm joints of the hug posture for each hand spacing the config offers (IK once each)."""
        h, solver, out = self.cfg.hug, PostureSolver(self.kinematics), {}
        for lateral in h.hand_lateral_m:
            right = HandPose((h.hand_forward_m, -lateral, h.hand_height_m), tuple(h.approach), tuple(h.closing))
            arms = solver.solve({"right": right, "left": mirrored(right)}, h.body_height_m, h.pos_tol_m, h.rot_tol_rad)
            if arms is not None:
                out[float(lateral)] = arms
        return out

    def new_episode(self) -> ChairEpisode:
        return ChairEpisode(tracker=ChairTracker(self.cfg.belief, self.cfg.settle.still_steps))

    def task_tree(self, board):
        return build_tree(board, self, self.cfg)

    # ------------------------------------------------------------------ perception
    def perceive(self, obs: dict, q: np.ndarray) -> None:
        p = self.cfg.perception
        points = object_cloud(obs, q[BASE_XY], p)
        # Both views every step: the belief takes its centre from the config's sources only, but
        # the seat seen from above also tells when the chair is between the arms (engaged).
        views = {"frame": frame_estimate(points, q), "seat": seat_estimate(points, q, p)}
        self.tracker.update(views, q)
        seen = [v for v in views.values() if v.seen]
        seat = views.get("seat")
        seat_ahead = np.nan
        if seat is not None and seat.seen and self.tracker.seen and \
                np.linalg.norm(seat.centre_xy - self.tracker.centre) <= self.cfg.belief.seat_frame_agree_m:
            seat_ahead = float(to_robot(q, seat.centre_xy)[0])  # a seat where the chair is believed to be
        self.board.update(q=q, chair_points=len(points), chair_half_width_m=self._half_width_in_sweep(points, q),
                          seat_ahead_m=seat_ahead,
                          chair_nearest_m=min((v.nearest_m for v in seen), default=np.inf),
                          chair_rear_ahead_m=min((v.rear_ahead_m for v in seen), default=np.nan),
                          chair_centre=self.tracker.centre)

    def _half_width_in_sweep(self, points: np.ndarray, q: np.ndarray) -> float:
        """How far to the side (robot frame) the chair reaches where the hands swing in: the hug
        posture's hands must end outside this."""
        a = self.cfg.approach
        if len(points) == 0:
            return 0.0
        p_R = to_robot(q, points)
        near = (p_R[:, 0] > a.sweep_x_m[0]) & (p_R[:, 0] < a.sweep_x_m[1]) & (p_R[:, 2] < a.sweep_z_max_m)
        return float(np.max(np.abs(p_R[near, 1]))) if np.any(near) else 0.0
