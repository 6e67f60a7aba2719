"""OpenCabinetDrawer and OpenCabinetDoor: the seed's behavior trees and our better ones.

    point cloud -> CabinetScene (merged handle, grasp candidates, opening) -> tree -> IK -> PID

Variants are configs (``configs/OpenCabinet{Drawer,Door}_{paper,default}.yaml``):
- paper: the seed's trees. Drawer: pre-grasp, grasp, close, drive the base back (arm frozen)
  until open. Door: pre-grasp, grasp, close, drive the base diagonally away from the hinge
  side until ajar, let go, go round the free edge and pry the door with the base.
- default: the drawer is pulled along a line target by the whole body and re-grasped when the
  handle slips; the door is led round the estimated hinge on its handle (the hand a little ahead
  of the door each step, the base following by IK), and pushed from behind its free edge when
  the handle is lost with the door ajar. Failed sub-goals retry with the next-best grasp, and
  after every attempt failed the tree starts over, so the whole episode is used.

Both let go (or keep holding, paper drawer) and hold still once open: success needs the link
static for 10 steps.

Perception comes from :mod:`az_manipulator.policies.cabinet_features` (a fast stand-in for
``az_manipulator.perception``, whose per-step cost does not fit the act() budget yet; see that
module). Nothing here imports the simulator.
"""
from __future__ import annotations

import numpy as np
import py_trees

from az_manipulator.behavior.leaves import Condition
from az_manipulator.behavior.retry import RetryWithNextGrasp
from az_manipulator.policies import cabinet_features as F
from az_manipulator.policies.base import Policy, task_of
from az_manipulator.policies.cabinet_config import CabinetPolicyConfig
from az_manipulator.policies.cabinet_motions import CabinetMotions
from az_manipulator.policies.cabinet_opening import pull_drawer, push_door, swing_door
from az_manipulator.policies.cabinet_scene import CabinetScene

HANDLE, LINK = 0, 1  # columns of the cabinet tasks' seg masks: [handle, target link, robot]
Sequence = py_trees.composites.Sequence
Selector = py_trees.composites.Selector


def load_cabinet_config(env_name: str, config) -> CabinetPolicyConfig:
    if isinstance(config, CabinetPolicyConfig):
        return config
    return CabinetPolicyConfig.load(task_of(env_name), config or "default")


class OpenCabinetPolicy(Policy):
    """Perception and the finishing moves both cabinet tasks share."""

    KIND = ""  # "drawer" | "door"

    def __init__(self, env_name: str, config=None):
        self.cfg = load_cabinet_config(env_name, config)
        self.motions = CabinetMotions(self)
        super().__init__(env_name, self.cfg)

    def reset(self) -> None:
        self.scene = CabinetScene(self.cfg, self.KIND)
        super().reset()

    # ------------------------------------------------------------------ perception
    def perceive(self, obs: dict, q: np.ndarray) -> None:
        handle, link = F.target_points(obs["pointcloud"], HANDLE, LINK)
        self.scene.update(handle, link)
        tcp = self.kinematics.tcp_pose(q, "right")
        prev = self.board.get("tcp", None)
        speed = 0.0 if prev is None else float(np.linalg.norm(tcp[:3, 3] - prev[:3, 3])) / self.controller.config.dt_s
        self.board.update(q=q, tcp=tcp, tcp_speed=speed, finger_width=float(np.sum(q[-2:])),
                          handle=self.scene.handle, progress=self.scene.progress)

    # ------------------------------------------------------------------ tree parts
    def finish(self) -> list:
        mo, t = self.motions, self.cfg.tree
        if t.release_at_end:
            return [mo.let_go("AfterOpen"), mo.hold_still()]
        return [mo.hold_still("HoldOpen", fingers="close")]

    def root(self, name: str, steps: list) -> py_trees.behaviour.Behaviour:
        task = Sequence(name, memory=True, children=steps)
        if self.cfg.tree.retry_whole_task:
            return task  # a failed root restarts on the next tick: the episode's time is used
        return Selector(f"{name}OrGiveUp", memory=True, children=[task, self.motions.hold_still("GaveUp")])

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

    def build_tree(self, board):
        mo = self.motions
        shared: dict = {}
        attempt = Sequence("GraspAndPull", memory=True, children=[
            mo.let_go(), mo.refresh_handle(), mo.pregrasp(shared), mo.grasp(shared), mo.close_gripper(),
            pull_drawer(mo, shared)])
        tries = RetryWithNextGrasp("TryGrasps", attempt, board, self.cfg.tree.max_attempts)
        return self.root("OpenCabinetDrawer", [mo.find_handle(), tries] + self.finish())


class OpenCabinetDoorPolicy(OpenCabinetPolicy):
    KIND = "door"

    def build_tree(self, board):
        mo, d = self.motions, self.cfg.door
        shared: dict = {}
        paper = d.mode == "base"
        swing_until = d.pull_until_rad if paper else d.goal_rad
        grasp_and_swing = [mo.let_go(), mo.refresh_handle(), mo.pregrasp(shared), mo.grasp(shared),
                           mo.close_gripper(), swing_door(mo, shared, swing_until)]
        if paper:  # the seed: once ajar, always let go and pry it further
            grasp_and_swing += [mo.let_go("ToPry"), push_door(mo, "Pry")]
        ajar = Condition("DoorAjar", lambda: (self.scene.progress or 0.0) >= d.push_min_rad)
        push_branch = Sequence("PushBranch", memory=True, children=[ajar, mo.let_go("ToPush"), push_door(mo)])
        is_open = Condition("DoorOpen", lambda: self.scene.at_limit or (self.scene.progress or 0.0) >= d.goal_rad)
        open_door = Selector("OpenDoor", memory=True, children=[
            is_open, push_branch, Sequence("GraspAndSwing", memory=True, children=grasp_and_swing)])
        tries = RetryWithNextGrasp("TryOpen", open_door, board, self.cfg.tree.max_attempts)
        return self.root("OpenCabinetDoor", [mo.find_handle(), tries] + self.finish())
