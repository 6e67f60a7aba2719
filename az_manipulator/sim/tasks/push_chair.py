"""PushChair-v0 (dual arm) on procedural or real swivel chairs (the contract: docs/tasks.md).

Orientation, as the original did it (ManiSkill2 ``push_chair.py``): the chair's seat *faces the
target* (its front, the side a sitter's knees point to, looks at the target) +- 0.4 pi, so its
backrest is on the far side; the robot stands behind the backrest, 0.8-1.2 m from the chair
within +- 0.2 pi of the direction the backrest faces (the chair's front yaw + pi), and faces
the chair +- 0.05 pi. It pushes the chair forward, by its backrest, into the target. The original
description ("its back facing the target", "within +- 0.2 pi of the chair's facing direction")
reads the other way round for the chair's yaw; the positions agree (robot, chair and target in a
row, the chair in the middle) and we follow the original code for the yaw.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien
import sapien.physx as physx

from ...planar import wrap_angle, yaw_of, yaw_quat_wxyz
from ..objects import dual_arm_splits as registry
from ..objects.builder import build_articulation, ignore_self_collisions
from ..objects.chair import CHAIR_DENSITY, CHAIR_SCALE, CHAIR_SURFACE_FRICTION, WHEEL_FRICTION
from ..objects.loading import articulation_bounds, read_folder_meta
from ..objects.partnet import ModelError, build_model, print_progress, read_urdf
from ..objects.sources import RealModel
from .base import ChallengeEnv, LevelPlan, is_static, link_pose, plan_model
from ..single import only

# docs/tasks.md, PushChair
TARGET_RADIUS = 0.15
CHAIR_TARGET_DIST = (0.8, 1.2)
CHAIR_YAW_NOISE = 0.4 * np.pi
ROBOT_CHAIR_DIST = (0.8, 1.2)
ROBOT_ANGLE_NOISE = 0.2 * np.pi
ROBOT_YAW_NOISE = 0.05 * np.pi
SEAT_JOINT_FRICTION = (0.05, 0.15)
SEAT_JOINT_DAMPING = (5.0, 15.0)
OTHER_JOINT_FRICTION = (0.0, 0.1)
OTHER_JOINT_DAMPING = (0.0, 0.5)
SUCCESS_DIST = 0.15
SUCCESS_TILT = 0.05 * np.pi
STATIC_MAX_V = 0.1
STATIC_MAX_ANG_V = 0.2
# Not in the contract: per-level draws for "other" joints, enough for any chair (the original
# data's chairs have at most 20 joints), taken in the chair's joint order.
MAX_OTHER_JOINTS = 32
# PartNet-Mobility convention for real folders: the seat link's z axis points forward.
PARTNET_SEAT_FRONT_AXIS = (0.0, 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class ChairPlan(LevelPlan):
    chair_xy: np.ndarray  # chair root position, world frame (m)
    chair_front_yaw: float  # world yaw the seat faces (rad)
    seat_friction: float  # seat swivel joint
    seat_damping: float
    joint_friction: np.ndarray  # (MAX_OTHER_JOINTS,) for the other joints, in the chair's joint order
    joint_damping: np.ndarray  # (MAX_OTHER_JOINTS,)


def tilt_of(pose: sapien.Pose) -> float:
    """Angle between the frame's z axis and the world's up."""
    z = pose.to_transformation_matrix()[:3, 2]
    return float(np.arccos(np.clip(z[2], -1.0, 1.0)))


class PushChairEnv(ChallengeEnv):
    """**Task:** push a swivel chair into the target at the origin and leave it standing there.

    The target is a red visual sphere (r = 0.15 m, no collision). The chair: scale 0.8, density
    200, surface friction 0.1, wheels 1. Physics solver: 15 position iterations.

    **Randomizations** (per level):
    - the chair of the split;
    - seat swivel joint friction ~ U(0.05, 0.15), damping ~ U(5, 15); other joints friction
      ~ U(0, 0.1), damping ~ U(0, 0.5);
    - the chair 0.8-1.2 m from the target in any direction, its seat facing the target +- 0.4 pi;
    - the robot 0.8-1.2 m from the chair within +- 0.2 pi of the backrest's facing direction,
      heading towards the chair +- 0.05 pi.

    **Success Conditions** (held 10 steps):
    - the chair root's xy within 0.15 m of the target;
    - tilt below 0.05 pi;
    - the chair static (max_v 0.1 m/s, max_ang_v 0.2 rad/s).
    """

    TASK = "PushChair"
    SOLVER_POSITION_ITERATIONS = 15  # docs/tasks.md PushChair

    def __init__(self, *args, split: str = "train", model_id: str | None = None, model_path: str | None = None,
                 model_scale: float = CHAIR_SCALE, objects: str = "procedural", object_scale: float | None = None,
                 **kwargs):
        self._select_models(registry.chair_models, "chair", split, model_id, model_path, model_scale, objects,
                            object_scale)
        super().__init__(*args, **kwargs)

    # ------------------------------------------------------------------ levels
    def _task_plan(self, rng, model_id) -> ChairPlan:
        entry = plan_model(rng, self.models, model_id)
        d = rng.uniform(*CHAIR_TARGET_DIST)
        theta = rng.uniform(-np.pi, np.pi)  # direction target -> chair
        chair_xy = d * np.array([np.cos(theta), np.sin(theta)])
        front_yaw = theta + np.pi + rng.uniform(-CHAIR_YAW_NOISE, CHAIR_YAW_NOISE)  # the seat looks at the target
        r = rng.uniform(*ROBOT_CHAIR_DIST)
        phi = front_yaw + np.pi + rng.uniform(-ROBOT_ANGLE_NOISE, ROBOT_ANGLE_NOISE)  # behind the backrest
        robot_xy = chair_xy + r * np.array([np.cos(phi), np.sin(phi)])
        robot_yaw = phi - np.pi + rng.uniform(-ROBOT_YAW_NOISE, ROBOT_YAW_NOISE)  # facing the chair
        # The joint dynamics are drawn in this order: seat friction, seat damping, others' friction, damping.
        seat_friction = float(rng.uniform(*SEAT_JOINT_FRICTION))
        seat_damping = float(rng.uniform(*SEAT_JOINT_DAMPING))
        joint_friction = rng.uniform(*OTHER_JOINT_FRICTION, size=MAX_OTHER_JOINTS)
        joint_damping = rng.uniform(*OTHER_JOINT_DAMPING, size=MAX_OTHER_JOINTS)
        return ChairPlan(entry=entry, robot_xy=robot_xy, robot_yaw=wrap_angle(robot_yaw),
                         chair_xy=chair_xy, chair_front_yaw=wrap_angle(front_yaw), seat_friction=seat_friction,
                         seat_damping=seat_damping, joint_friction=joint_friction, joint_damping=joint_damping)

    # ------------------------------------------------------------------ scene
    def _task_load(self, plan: ChairPlan):
        entry = plan.entry
        if isinstance(entry, RealModel):
            self._load_real(entry)
        else:
            spec = registry.generate_dual(entry)
            self.chair = build_articulation(self.scene, spec, "chair", fix_root=False)
            self.chair_meta = dict(spec.meta)
            self.model_id = entry.model_id
            self.seat_joint_name = spec.meta["seat_joint"]
            self.seat_link = self.chair.links_map[spec.meta["seat_link"]]
            self.seat_front_axis = np.asarray(spec.meta["seat_front_axis"], float)
            self.initial_qpos = dict(spec.meta["initial_qpos"])
            self.root_rotation = None
        self.chair_root = self.chair.links[0]
        self._build_target_indicator()

    def _load_real(self, entry: RealModel):
        model = read_urdf(entry.urdf)
        self.chair = build_model(self.scene, model, "chair", entry.scale, False, density=CHAIR_DENSITY,
                                 friction=CHAIR_SURFACE_FRICTION, progress=print_progress)
        ignore_self_collisions(self.chair)  # PartNet meshes overlap; the original ignored seat-support contacts
        self._set_wheel_friction(model.visuals)
        meta = read_folder_meta(model.folder)
        self.chair_meta = meta
        self.model_id = entry.model_id
        self.seat_joint_name, self.seat_link = self._find_seat_joint(model.visuals)
        self.seat_front_axis = np.asarray(meta.get("seat_front_axis", PARTNET_SEAT_FRONT_AXIS), float)
        # ManiSkill3's metadata of the original chairs: joint positions (active-joint order) and the
        # root orientation they stand upright in (wxyz); the level turns the chair about z on top.
        names = [j.name for j in self.chair.get_active_joints()]
        qpos = entry.meta.get("initial_qpos")
        self.initial_qpos = dict(zip(names, map(float, qpos))) if qpos is not None and len(qpos) == len(names) else {}
        rotation = entry.meta.get("rotation")
        self.root_rotation = sapien.Pose(q=np.asarray(rotation, float)) if rotation is not None else None

    def _set_wheel_friction(self, visuals: dict):
        """As the original: every collision shape of a link with a 'wheel' visual gets friction 1."""
        material = physx.PhysxMaterial(WHEEL_FRICTION, WHEEL_FRICTION, 0.0)
        for link in self.chair.get_links():
            if any("wheel" in n for n in visuals.get(link.name, [])):
                for shape in only(link).get_collision_shapes():
                    shape.set_physical_material(material)

    def _find_seat_joint(self, visuals: dict):
        """The seat swivel: PartNet's joint below a 'helper' link, else the joint whose child carries
        a 'seat' visual."""
        joints = self.chair.get_active_joints()
        for j in joints:
            if j.parent_link is not None and "helper" in j.parent_link.name:
                return j.name, j.child_link
        for j in joints:
            if any("seat" in n for n in visuals.get(j.child_link.name, [])):
                return j.name, j.child_link
        raise ModelError(f"chair {self.model_id} has no seat swivel joint (no 'helper' parent link, "
                         "no joint moving a 'seat' visual)")

    def _build_target_indicator(self):
        builder = self.scene.create_actor_builder()
        builder.add_sphere_visual(radius=TARGET_RADIUS, material=sapien.render.RenderMaterial(base_color=[1, 0, 0, 1]))
        builder.initial_pose = sapien.Pose()
        self.target_indicator = builder.build_static(name="target_indicator")

    # ------------------------------------------------------------------ reset
    def _task_initialize(self, plan: ChairPlan):
        art = only(self.chair)
        self._joints = self.chair.get_active_joints()
        names = [j.name for j in self._joints]
        art.set_qpos(np.array([self.initial_qpos.get(n, 0.0) for n in names]))
        art.set_qvel(np.zeros(len(names)))
        self._set_joint_dynamics(plan)
        self._place_chair(plan)

    def _set_joint_dynamics(self, plan: ChairPlan):
        other = 0
        for j in self._joints:
            pj = only(j)
            if j.name == self.seat_joint_name:
                pj.set_friction(plan.seat_friction)
                pj.set_drive_properties(0.0, plan.seat_damping)
            else:
                pj.set_friction(float(plan.joint_friction[other % MAX_OTHER_JOINTS]))
                pj.set_drive_properties(0.0, float(plan.joint_damping[other % MAX_OTHER_JOINTS]))
                other += 1

    def _place_chair(self, plan: ChairPlan):
        """Seat front towards ``chair_front_yaw``, root at ``chair_xy``, lowest collision point on the floor."""
        art = only(self.chair)
        upright = self.root_rotation or sapien.Pose()
        art.set_root_pose(upright)
        turn = plan.chair_front_yaw - self.chair_front_yaw()
        art.set_root_pose(sapien.Pose([*plan.chair_xy, 0.0], yaw_quat_wxyz(turn)) * upright)
        lo, _ = articulation_bounds(self.chair)
        root = art.get_root_pose()
        art.set_root_pose(sapien.Pose(root.p - np.array([0.0, 0.0, lo[2]]), root.q))
        self.set_chair_velocity()

    def chair_front_yaw(self) -> float:
        """World yaw of the direction the seat faces."""
        m = link_pose(self.seat_link).to_transformation_matrix()
        return yaw_of(m[:3, :3] @ self.seat_front_axis)

    # ------------------------------------------------------------------ success
    def _task_tracked_poses(self):
        return {"chair": link_pose(self.chair_root)}

    def _task_flags(self, prev, now):
        pose = now["chair"]
        dist = float(np.linalg.norm(np.asarray(pose.p[:2])))
        tilt = tilt_of(pose)
        return {"chair_close_to_target": dist < SUCCESS_DIST,
                "chair_standing": tilt < SUCCESS_TILT,
                "chair_static": is_static(prev["chair"], pose, STATIC_MAX_V, STATIC_MAX_ANG_V),
                "dist_to_target": dist,
                "tilt": tilt}

    def _task_success_flags(self):
        return ("chair_close_to_target", "chair_standing", "chair_static")

    def _task_masks(self):
        return [self.robot_ids]

    # ------------------------------------------------------------------ privileged access (tests, oracles)
    def chair_pose(self) -> sapien.Pose:
        return link_pose(self.chair_root)

    def set_chair_pose(self, pose: sapien.Pose) -> None:
        """Teleport the chair's root; the static check starts from the new pose."""
        only(self.chair).set_root_pose(pose)
        self._prev_poses = self._task_tracked_poses()

    def set_chair_velocity(self, linear=(0.0, 0.0, 0.0), angular=(0.0, 0.0, 0.0)) -> None:
        """Root velocity (world frame); every joint velocity to zero."""
        art = only(self.chair)
        art.set_root_linear_velocity(np.asarray(linear, float))
        art.set_root_angular_velocity(np.asarray(angular, float))
        art.set_qvel(np.zeros(art.dof))

    def chair_qpos(self) -> np.ndarray:
        return np.asarray(only(self.chair).get_qpos(), float)
