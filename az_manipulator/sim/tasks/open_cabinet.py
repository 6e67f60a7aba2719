"""OpenCabinetDrawer-v0 and OpenCabinetDoor-v0 (single arm) on procedural cabinets.

Contract (ms1-tasks.md): cabinet fixed at the origin, bottom at z = 0, front facing -x, every
joint at its lower limit; per level joint friction U(0.05, 0.15) and damping U(5, 20) (drawn
per joint, as the original did); surface friction 1; collisions between the cabinet's links
ignored. Success: target joint >= lower + 0.9 (upper - lower) and the target link static
(max_v 0.1 m/s, max_ang_v 1 rad/s), held 10 steps.
"""
from __future__ import annotations

import numpy as np
import sapien

from .. import contract as C
from ..objects import splits
from ..objects.builder import build_articulation
from ..objects.loading import articulation_bounds, handle_links, load_partnet_folder
from ..observation import SegmentationIds, link_entity_ids, render_shape_ids
from .base import ChallengeEnv, is_static, link_pose, plan_model

class OpenCabinetEnv(ChallengeEnv):
    KIND = ""  # "drawer" | "door"
    JOINT_TYPES: tuple[str, ...] = ()

    def __init__(self, *args, split: str = "train", model_id: str | None = None, link_index: int | None = None,
                 model_path: str | None = None, model_scale: float = 1.0, **kwargs):
        self._select_models(lambda s: splits.cabinet_models(self.KIND, s), f"{self.KIND} cabinet", split, model_id,
                            model_path, model_scale)
        if link_index is not None:
            entries = [m for m in self.models if m.model_id == model_id] if model_id else []
            if model_id is None and model_path is None:
                raise ValueError("link_index needs model_id (or model_path)")
            n = entries[0].num_target_links if entries else None
            if not isinstance(link_index, (int, np.integer)) or link_index < 0 or (n is not None and link_index >= n):
                raise ValueError(f"link_index {link_index!r} invalid for {model_id}: valid 0..{(n or 1) - 1}")
        self.fixed_link_index = link_index
        super().__init__(*args, **kwargs)

    # ------------------------------------------------------------------ levels
    def _task_plan(self, rng, level):
        entry, load_key = plan_model(rng, self.models, self.fixed_model_id, self.model_path)
        target_u = float(rng.random())  # resolved into a link index once the model's targets are known
        d = rng.uniform(*C.CABINET_ROBOT_DIST)
        t = rng.uniform(*C.CABINET_ROBOT_ANGLE)
        xy = np.asarray(C.CABINET_ROBOT_CENTER) + d * np.array([np.cos(t), np.sin(t)])
        yaw = t - np.pi + rng.uniform(-C.CABINET_ROBOT_YAW_NOISE, C.CABINET_ROBOT_YAW_NOISE)
        # 16 draws per quantity: enough for any cabinet's joints, drawn in a fixed order.
        friction = rng.uniform(*C.CABINET_JOINT_FRICTION, size=16)
        damping = rng.uniform(*C.CABINET_JOINT_DAMPING, size=16)
        return dict(entry=entry, load_key=load_key, target_u=target_u, robot_xy=xy, robot_yaw=float(yaw),
                    joint_friction=friction, joint_damping=damping)

    # ------------------------------------------------------------------ scene
    def _task_load(self, plan):
        entry = plan["entry"]
        if entry is None:
            self.cabinet = load_partnet_folder(self.scene, self.model_path, "cabinet", self.model_scale, True,
                                               density=500.0, friction=C.CABINET_SURFACE_FRICTION)
            self.target_link_names = handle_links(self.cabinet, self.JOINT_TYPES)
            self.model_id = str(self.model_path)
        else:
            spec = splits.generate(entry)
            self.cabinet = build_articulation(self.scene, spec, "cabinet", fix_root=True)
            self.target_link_names = list(spec.meta["target_links"])
            self.model_id = entry.model_id
        if not self.target_link_names:
            raise ValueError(f"cabinet {self.model_id} has no {self.KIND} with a handle")
        # Place the bottom at z = 0, centred at the origin in xy (a real model's frame is arbitrary).
        lo, hi = articulation_bounds(self.cabinet)
        shift = np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
        root = self.cabinet._objs[0].root
        root.entity_pose = sapien.Pose(root.entity_pose.p + shift, root.entity_pose.q)
        self._active_joint_names = [j.name for j in self.cabinet._objs[0].get_active_joints()]

    def _task_initialize(self, plan):
        art = self.cabinet._objs[0]
        ms_joints = self.cabinet.get_active_joints()  # ManiSkill wrappers: unprefixed names, physx order
        joints = [j._objs[0] for j in ms_joints]
        n = len(self.target_link_names)
        idx = self.fixed_link_index if self.fixed_link_index is not None else min(int(plan["target_u"] * n), n - 1)
        self.target_index = idx
        self.target_link = self.cabinet.links_map[self.target_link_names[idx]]
        self.target_qidx = next(k for k, j in enumerate(ms_joints) if j.child_link.name == self.target_link.name)
        self.target_joint = joints[self.target_qidx]
        lows = np.array([j.limit[0][0] if np.isfinite(j.limit[0][0]) else 0.0 for j in joints])
        art.set_qpos(lows)
        art.set_qvel(np.zeros(len(joints)))
        for k, j in enumerate(joints):
            j.set_friction(float(plan["joint_friction"][k % 16]))
            j.set_drive_properties(0.0, float(plan["joint_damping"][k % 16]))
        self.target_limits = np.array(self.target_joint.limit[0], dtype=float)
        self._masks = [
            SegmentationIds(shape_ids=render_shape_ids(self.target_link, "handle")),
            SegmentationIds(entity_ids=link_entity_ids([self.target_link])),
            self.robot_ids,
        ]

    # ------------------------------------------------------------------ success
    def target_qpos(self) -> float:
        return float(self.cabinet._objs[0].get_qpos()[self.target_qidx])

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
        art = self.cabinet._objs[0]
        q = art.get_qpos()
        q[self.target_qidx] = value
        art.set_qpos(q)
        art.set_qvel(np.zeros_like(q))


class OpenCabinetDrawerEnv(OpenCabinetEnv):
    TASK = "OpenCabinetDrawer"
    KIND = "drawer"
    JOINT_TYPES = ("prismatic",)


class OpenCabinetDoorEnv(OpenCabinetEnv):
    TASK = "OpenCabinetDoor"
    KIND = "door"
    JOINT_TYPES = ("revolute", "revolute_unwrapped")
