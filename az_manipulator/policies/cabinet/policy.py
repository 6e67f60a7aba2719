"""OpenCabinetDrawer and OpenCabinetDoor:

    point cloud -> CabinetEpisode (merged handle, grasp candidates, opening) -> tree -> IK -> PID

Variants are configs (``az_manipulator/configs/OpenCabinet{Drawer,Door}/{default,paper}.yaml``);
the trees: :mod:`.tree`. Nothing here imports the simulator.
"""
from __future__ import annotations

import numpy as np

from az_manipulator.behavior.blackboard import FeatureBoard
from az_manipulator.policies.base import Policy, task_of
from az_manipulator.policies.cabinet import perception as P
from az_manipulator.policies.cabinet.clearance import obstacle_points
from az_manipulator.policies.cabinet.behaviours import FINGER_WIDTH, Q, SIDE, TCP, TCP_SPEED, CabinetRobot
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.episode import EPISODE_KEY, CabinetEpisode
from az_manipulator.policies.cabinet.tree import door_tree, drawer_tree
from az_manipulator.robot_geometry import finger_width

HANDLE, LINK, ROBOT = 0, 1, 2  # columns of the cabinet tasks' seg masks: [handle, target link, robot]


def load_cabinet_config(env_name: str, config) -> CabinetPolicyConfig:
    if isinstance(config, CabinetPolicyConfig):
        return config
    return CabinetPolicyConfig.load(task_of(env_name), config or "default")


class OpenCabinetPolicy(Policy):
    """Perception and the failure report both cabinet tasks share."""

    KIND = ""  # "drawer" | "door"

    def __init__(self, env_name: str, config=None):
        self.cfg = load_cabinet_config(env_name, config)
        self.robot = CabinetRobot(self)
        super().__init__(env_name, self.cfg)

    def reset(self) -> None:
        self.episode = CabinetEpisode(self.cfg, self.KIND)
        super().reset()

    def build_tree(self, board: FeatureBoard):
        board.set(EPISODE_KEY, self.episode)
        return self.tree(board)

    def tree(self, board: FeatureBoard):
        raise NotImplementedError

    # ------------------------------------------------------------------ perception
    def perceive(self, obs: dict, q: np.ndarray) -> None:
        handle, link = P.target_points(obs["pointcloud"], HANDLE, LINK)
        centre = self.episode.obstacle_centre()
        if centre is not None:  # only while the candidates may still change: the closed, untouched front
            c = self.cfg.grasp.clearance
            self.episode.add_obstacles(obstacle_points(obs["pointcloud"], HANDLE, LINK, ROBOT, centre, c.radius_m))
        self.episode.update(handle, link)
        X_WG = self.kinematics.tcp_pose(q, SIDE)
        prev = self.board.get(TCP, None)
        speed = 0.0 if prev is None else float(np.linalg.norm(X_WG[:3, 3] - prev[:3, 3])) / self.controller.config.dt_s
        self.board.update(**{Q: q, TCP: X_WG, TCP_SPEED: speed, FINGER_WIDTH: finger_width(q, SIDE),
                             "handle": self.episode.handle, "progress": self.episode.progress})

    # ------------------------------------------------------------------ reporting
    def report_failure(self) -> str | None:
        """Where the tree is now and the last thing that failed: what an episode that ends here
        failed on. None while nothing has failed and the tree is still on its way."""
        last = self.runner.last_failure_message
        tip = self.runner.root.tip()
        active = f"{tip.name}: {tip.feedback_message}" if tip is not None and tip.feedback_message else \
            (tip.name if tip is not None else None)
        if last is None:
            return self._ik_note()
        if tip is not None and tip.name == self.runner.last_failure:
            return last
        return f"in {active} after {last}"

    def _ik_note(self) -> str | None:
        r = self.board.get("ik_result", None)
        return None if r is None or r.success else f"IK failed: {r.failure}"


class OpenCabinetDrawerPolicy(OpenCabinetPolicy):
    KIND = "drawer"

    def tree(self, board: FeatureBoard):
        return drawer_tree(board, self.robot, self.cfg)


class OpenCabinetDoorPolicy(OpenCabinetPolicy):
    KIND = "door"

    def tree(self, board: FeatureBoard):
        return door_tree(board, self.robot, self.cfg)
