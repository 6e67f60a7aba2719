"""OpenCabinetDrawer-v0 and OpenCabinetDoor-v0 (single arm) on procedural or real cabinets
(the contract: docs/tasks.md). Joint friction and damping are drawn per joint, as the original did."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien

from .. import contract as C
from ..objects import splits
from ..objects.builder import build_articulation
from ..objects.builder import ignore_self_collisions
from ..objects.loading import articulation_bounds
from ..objects.partnet import DOOR_JOINTS, DRAWER_JOINTS, NoTargetError, build_model, print_progress, read_urdf, require_targets
from ..objects.sources import RealModel
from ..observation import SegmentationIds, link_entity_ids, render_shape_ids
from .base import ChallengeEnv, LevelPlan, is_static, link_pose, plan_model
from ..single import only


CABINET_DENSITY = 500.0  # kg/m^3 of real models (fixed root: it only weighs the moving links)
JOINT_DRAWS = 16  # friction and damping values drawn per level: enough for any cabinet's joints


@dataclass(frozen=True, eq=False)
class CabinetPlan(LevelPlan):
    real_targets: list[str] | None  # a real model's target links (URDF names); None for procedural ones
    target_u: float  # in [0, 1): picks the target link once the model's targets are known
    joint_friction: np.ndarray  # (JOINT_DRAWS,), joint k takes entry k % JOINT_DRAWS
    joint_damping: np.ndarray  # (JOINT_DRAWS,)


class OpenCabinetEnv(ChallengeEnv):
    """**Task:** open the target drawer or door of a cabinet far enough and let it rest.

    The cabinet stands fixed at the origin, bottom at z = 0, front facing -x, every joint at its
    lower limit; surface friction 1; its links never collide with each other.

    **Randomizations** (per level):
    - the cabinet of the split, and the target among its drawers / doors with a handle;
    - each joint's friction ~ U(0.05, 0.15) and damping ~ U(5, 20);
    - the robot base at (0, 0.8) + d (cos t, sin t), d ~ U(1.6, 1.8) m, t ~ U(0.9 pi, 1.1 pi),
      heading t - pi + U(-0.05 pi, 0.05 pi).

    **Success Conditions** (held 10 steps):
    - the target joint >= lower + 0.9 (upper - lower);
    - the target link static (max_v 0.1 m/s, max_ang_v 1 rad/s).
    """

    KIND = ""  # "drawer" | "door"
    URDF_JOINT_TYPES: tuple[str, ...] = ()  # URDF joint types of the targets

    def __init__(self, *args, split: str = "train", model_id: str | None = None, link_index: int | None = None,
                 model_path: str | None = None, model_scale: float = 1.0, objects: str = "procedural",
                 object_scale: float | None = None, **kwargs):
        self._select_models(lambda s: splits.cabinet_models(self.KIND, s), f"{self.KIND} cabinet", split, model_id,
                            model_path, model_scale, objects, object_scale)
        if link_index is not None:
            if self.fixed_model_id is None:
                raise ValueError("link_index needs model_id (or model_path)")
            entry = next(m for m in self.models if m.model_id == self.fixed_model_id)
            n = len(self._real_targets(entry)) if isinstance(entry, RealModel) else entry.num_target_links
            if not isinstance(link_index, (int, np.integer)) or link_index < 0 or link_index >= n:
                raise ValueError(f"link_index {link_index!r} invalid for {self.fixed_model_id}: valid 0..{n - 1}")
        self.fixed_link_index = link_index
        super().__init__(*args, **kwargs)

    # ------------------------------------------------------------------ levels
    def _task_plan(self, rng, model_id) -> CabinetPlan:
        entry = plan_model(rng, self.models, model_id)
        # A real model without a target fails here, before the scene is touched.
        real_targets = self._real_targets(entry) if isinstance(entry, RealModel) else None
        target_u = float(rng.random())  # resolved into a link index once the model's targets are known
        d = rng.uniform(*C.CABINET_ROBOT_DIST)
        t = rng.uniform(*C.CABINET_ROBOT_ANGLE)
        xy = np.asarray(C.CABINET_ROBOT_CENTER) + d * np.array([np.cos(t), np.sin(t)])
        yaw = t - np.pi + rng.uniform(-C.CABINET_ROBOT_YAW_NOISE, C.CABINET_ROBOT_YAW_NOISE)
        friction = rng.uniform(*C.CABINET_JOINT_FRICTION, size=JOINT_DRAWS)
        damping = rng.uniform(*C.CABINET_JOINT_DAMPING, size=JOINT_DRAWS)
        return CabinetPlan(entry=entry, robot_xy=xy, robot_yaw=float(yaw), real_targets=real_targets,
                           target_u=target_u, joint_friction=friction, joint_damping=damping)

    # ------------------------------------------------------------------ scene
    def _real_targets(self, entry: RealModel) -> list[str]:
        return require_targets(read_urdf(entry.urdf), self.URDF_JOINT_TYPES, f"{self.KIND} with a handle")

    def _task_load(self, plan: CabinetPlan):
        entry = plan.entry
        if isinstance(entry, RealModel):
            self.cabinet = build_model(self.scene, read_urdf(entry.urdf), "cabinet", entry.scale, True,
                                       density=CABINET_DENSITY, friction=C.CABINET_SURFACE_FRICTION,
                                       progress=print_progress)
            ignore_self_collisions(self.cabinet)  # the contract: the cabinet's links never collide
            self.target_link_names = list(plan.real_targets)
        else:
            spec = splits.generate(entry)
            self.cabinet = build_articulation(self.scene, spec, "cabinet", fix_root=True)
            self.target_link_names = list(spec.meta["target_links"])
        self.model_id = entry.model_id
        if not self.target_link_names:
            raise NoTargetError(f"cabinet {self.model_id} has no {self.KIND} with a handle")

    def _stand_at_origin(self):
        """Bottom at z = 0, centred on the origin in xy, from the collision geometry at the current
        joint positions (a real model's frame is arbitrary). Runs after every reset: ManiSkill
        puts the root back on its initial pose when it resets the scene."""
        root = only(self.cabinet)
        root.set_root_pose(sapien.Pose())
        lo, hi = articulation_bounds(self.cabinet)
        shift = np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
        root.set_root_pose(sapien.Pose(shift))

    def _task_initialize(self, plan: CabinetPlan):
        art = only(self.cabinet)
        ms_joints = self.cabinet.get_active_joints()  # ManiSkill wrappers: unprefixed names, physx order
        joints = [only(j) for j in ms_joints]
        n = len(self.target_link_names)
        idx = self.fixed_link_index if self.fixed_link_index is not None else min(int(plan.target_u * n), n - 1)
        self.target_index = idx
        self.target_link = self.cabinet.links_map[self.target_link_names[idx]]
        self.target_qidx = next(k for k, j in enumerate(ms_joints) if j.child_link.name == self.target_link.name)
        self.target_joint = joints[self.target_qidx]
        lows = np.array([j.limit[0][0] if np.isfinite(j.limit[0][0]) else 0.0 for j in joints])
        art.set_qpos(lows)
        art.set_qvel(np.zeros(len(joints)))
        self._stand_at_origin()
        for k, j in enumerate(joints):
            j.set_friction(float(plan.joint_friction[k % JOINT_DRAWS]))
            j.set_drive_properties(0.0, float(plan.joint_damping[k % JOINT_DRAWS]))
        self.target_limits = np.array(self.target_joint.limit[0], dtype=float)
        self._masks = [
            SegmentationIds(shape_ids=render_shape_ids(self.target_link, "handle")),
            SegmentationIds(entity_ids=link_entity_ids([self.target_link])),
            self.robot_ids,
        ]

    # ------------------------------------------------------------------ success
    def target_qpos(self) -> float:
        return float(only(self.cabinet).get_qpos()[self.target_qidx])

    def open_fraction(self) -> float:
        lo, hi = self.target_limits
        return (self.target_qpos() - lo) / (hi - lo)

    def _task_tracked_poses(self):
        return {"target": link_pose(self.target_link)}

    def _task_flags(self, prev, now):
        return {"open_enough": self.open_fraction() >= C.CABINET_OPEN_FRACTION,
                "link_static": is_static(prev["target"], now["target"], C.CABINET_MAX_V, C.CABINET_MAX_ANG_V),
                "open_fraction": self.open_fraction(),
                "target_qpos": self.target_qpos()}

    def _task_success_flags(self):
        return ("open_enough", "link_static")

    def _task_masks(self):
        return self._masks

    # ------------------------------------------------------------------ privileged access
    def set_target_qpos(self, value: float) -> None:
        """Test/oracle helper: put the target joint at ``value`` with zero velocity."""
        art = only(self.cabinet)
        q = art.get_qpos()
        q[self.target_qidx] = value
        art.set_qpos(q)
        art.set_qvel(np.zeros_like(q))


class OpenCabinetDrawerEnv(OpenCabinetEnv):
    """OpenCabinetDrawer-v0: the target is a drawer (prismatic joint); see :class:`OpenCabinetEnv`."""

    TASK = "OpenCabinetDrawer"
    KIND = "drawer"
    URDF_JOINT_TYPES = DRAWER_JOINTS


class OpenCabinetDoorEnv(OpenCabinetEnv):
    """OpenCabinetDoor-v0: the target is a door (revolute joint); see :class:`OpenCabinetEnv`."""

    TASK = "OpenCabinetDoor"
    KIND = "door"
    URDF_JOINT_TYPES = DOOR_JOINTS
