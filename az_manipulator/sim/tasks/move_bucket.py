"""MoveBucket-v0 (dual arm) on procedural or real buckets (the contract: docs/tasks.md).

Robot side, as the original did it (ManiSkill2 ``move_bucket.py``): its angle ``theta`` (named
``init_bucket_to_target_theta`` there) is the direction from the target *to* the bucket, and the
robot stands at ``bucket + d (cos, sin)(theta + U(-0.4 pi, 0.4 pi))``: on the far side of the
bucket from the target, so the bucket lies between robot and target and the robot carries it
forward. The original description's "within +- 0.4 pi of the bucket-to-target direction" echoes the variable's
name; we follow the code, which is what the original episodes did.

The ball is dropped from just above the bucket's top onto its centre, as in the original, and
the physics runs (robot held still, then put back exactly on its start pose) until ball and bucket
are at rest, at least 25 steps (the original's count) and at most 1 s.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien
import sapien.physx as physx

from ...planar import wrap_angle, yaw_quat_wxyz
from .. import contract as C
from ..objects import dual_arm_splits as registry
from ..objects.bucket import BUCKET_DENSITY, BUCKET_SCALE, BUCKET_SURFACE_FRICTION
from ..objects.builder import build_articulation, ignore_self_collisions
from ..objects.loading import articulation_bounds, link_local_bounds, link_world_bounds, read_folder_meta
from ..objects.partnet import build_model, print_progress, read_urdf
from ..objects.sources import RealModel
from .base import ChallengeEnv, LevelPlan, is_static, link_pose, plan_model
from .push_chair import tilt_of
from ..single import only

# docs/tasks.md, MoveBucket
PLATFORM_HALF_SIZE = (0.3, 0.3, 0.1)
PLATFORM_FRICTION = 0.5  # the original's platform material
BALL_RADIUS = 0.05
BALL_DENSITY = 1000.0
BALL_COLOR = (0.0, 1.0, 1.0, 1.0)
BALL_FRICTION = 0.5  # not in the contract: the original ball used the scene default, 0.5 in MS1
BALL_DROP_CLEARANCE = 0.01  # m below a real bucket's top, so the ball starts clear of the rim
HANDLE_RANGE_SHRINK = 0.1  # of the range's length, at each end
BUCKET_TARGET_DIST = (0.8, 1.2)
ROBOT_BUCKET_DIST = (0.6, 0.8)
ROBOT_ANGLE_NOISE = 0.4 * np.pi
ROBOT_YAW_NOISE = 0.05 * np.pi
SUCCESS_DIST = 0.3
SUCCESS_TILT = 0.1 * np.pi
STATIC_MAX_V = 0.1
STATIC_MAX_ANG_V = 0.2
# Not in the contract: how the ball is left to settle before the episode starts.
SETTLE_MIN_STEPS = 25  # physics steps, the original's count
SETTLE_MAX_STEPS = 500  # 1 s at 500 Hz
SETTLE_STILL_STEPS = 10
SETTLE_SPEED = 1e-3  # m/s, ball and bucket


@dataclass(frozen=True, eq=False)
class BucketPlan(LevelPlan):
    bucket_xy: np.ndarray  # bucket root position, world frame (m)
    bucket_yaw: float  # bucket root heading (rad)
    bucket_to_target_theta: float  # direction from the target to the bucket (rad), the original's name


def _rigid(actor):
    return only(actor).find_component_by_type(physx.PhysxRigidDynamicComponent)


class MoveBucketEnv(ChallengeEnv):
    """**Task:** move a bucket with a ball in it onto the target platform, ball still inside.

    The platform: a static 0.6 x 0.6 x 0.2 m box centred on the origin (top at z = 0.1). The
    bucket: scale 0.3, density 1000, surface friction 0.5, its handle's range cut 10 % at each
    end. One cyan ball (r = 0.05 m, density 1000) is dropped in and settles before the episode.

    **Randomizations** (per level):
    - the bucket of the split, 0.8-1.2 m from the target in any direction, random yaw;
    - the robot 0.6-0.8 m from the bucket within +- 0.4 pi of the target-to-bucket direction,
      heading towards the bucket +- 0.05 pi.

    **Success Conditions** (held 10 steps):
    - the ball's centre inside the bucket body's local bounding box;
    - the bucket root's xy within 0.3 m of the target;
    - tilt below 0.1 pi;
    - the bucket static (max_v 0.1 m/s, max_ang_v 0.2 rad/s).
    """

    TASK = "MoveBucket"

    def __init__(self, *args, split: str = "train", model_id: str | None = None, model_path: str | None = None,
                 model_scale: float = BUCKET_SCALE, objects: str = "procedural", object_scale: float | None = None,
                 **kwargs):
        self._select_models(registry.bucket_models, "bucket", split, model_id, model_path, model_scale, objects,
                            object_scale)
        super().__init__(*args, **kwargs)

    # ------------------------------------------------------------------ levels
    def _task_plan(self, rng, model_id) -> BucketPlan:
        entry = plan_model(rng, self.models, model_id)
        d = rng.uniform(*BUCKET_TARGET_DIST)
        theta = rng.uniform(-np.pi, np.pi)  # direction target -> bucket
        bucket_xy = d * np.array([np.cos(theta), np.sin(theta)])
        bucket_yaw = rng.uniform(-np.pi, np.pi)
        r = rng.uniform(*ROBOT_BUCKET_DIST)
        phi = theta + rng.uniform(-ROBOT_ANGLE_NOISE, ROBOT_ANGLE_NOISE)  # beyond the bucket, away from the target
        robot_xy = bucket_xy + r * np.array([np.cos(phi), np.sin(phi)])
        robot_yaw = phi - np.pi + rng.uniform(-ROBOT_YAW_NOISE, ROBOT_YAW_NOISE)  # facing the bucket
        return BucketPlan(entry=entry, robot_xy=robot_xy, robot_yaw=wrap_angle(robot_yaw),
                          bucket_xy=bucket_xy, bucket_yaw=float(bucket_yaw), bucket_to_target_theta=float(theta))

    # ------------------------------------------------------------------ scene
    def _task_load(self, plan: BucketPlan):
        entry = plan.entry
        self.is_real = isinstance(entry, RealModel)
        if self.is_real:
            model = read_urdf(entry.urdf)
            self.bucket = build_model(self.scene, model, "bucket", entry.scale, False, density=BUCKET_DENSITY,
                                      friction=BUCKET_SURFACE_FRICTION, progress=print_progress)
            ignore_self_collisions(self.bucket)
            meta, factor = read_folder_meta(model.folder), entry.scale
        else:
            spec = registry.generate_dual(entry)
            self.bucket = build_articulation(self.scene, spec, "bucket", fix_root=False)
            meta, factor = dict(spec.meta), 1.0
        self.model_id = entry.model_id
        self.bucket_meta = meta
        self.rim_height = meta["rim_height"] * factor if "rim_height" in meta else None
        self.rim_thickness = meta["rim_thickness"] * factor if "rim_thickness" in meta else None
        self.rim_graspable = meta.get("graspable")
        self.bucket_root = self.bucket.links[0]
        joints = self.bucket.get_active_joints()
        # As the original: the body is the parent of the (first) handle joint.
        self.body_link = joints[0].parent_link if joints else self.bucket_root
        self.body_bbox = link_local_bounds(self.body_link)
        self._shrink_handle_range()
        self._build_platform()
        self._build_ball()

    def _shrink_handle_range(self):
        self.handle_limits = []
        for j in self.bucket.get_active_joints():
            pj = only(j)
            lo, hi = np.asarray(pj.get_limit(), float)[0]
            if np.isfinite(lo) and np.isfinite(hi):
                v = HANDLE_RANGE_SHRINK * (hi - lo)
                lo, hi = lo + v, hi - v
                pj.set_limit(np.array([[lo, hi]]))
            self.handle_limits.append((float(lo), float(hi)))

    def _build_platform(self):
        builder = self.scene.create_actor_builder()
        material = physx.PhysxMaterial(PLATFORM_FRICTION, PLATFORM_FRICTION, 0.0)
        builder.add_box_collision(half_size=PLATFORM_HALF_SIZE, material=material)
        builder.add_box_visual(half_size=PLATFORM_HALF_SIZE,
                               material=sapien.render.RenderMaterial(base_color=[0.8, 0.8, 0.8, 1.0], roughness=0.9))
        builder.initial_pose = sapien.Pose()  # centred on the origin: top at z = 0.1
        self.platform = builder.build_static(name="target_platform")

    def _build_ball(self):
        builder = self.scene.create_actor_builder()
        material = physx.PhysxMaterial(BALL_FRICTION, BALL_FRICTION, 0.0)
        builder.add_sphere_collision(radius=BALL_RADIUS, material=material, density=BALL_DENSITY)
        builder.add_sphere_visual(radius=BALL_RADIUS,
                                  material=sapien.render.RenderMaterial(base_color=list(BALL_COLOR)))
        builder.initial_pose = sapien.Pose([0.0, 0.0, 3.0])
        self.ball = builder.build(name="ball")

    # ------------------------------------------------------------------ reset

    def _task_initialize(self, plan: BucketPlan):
        art = only(self.bucket)
        art.set_qpos(np.array([lo for lo, _ in self.handle_limits]))  # handle at its (shrunk) lower limit
        art.set_qvel(np.zeros(art.dof))
        self._place_bucket(plan)
        self.set_ball_position(self._ball_drop_point())
        self.settle_steps = self._settle()
        qpos = self.agent.start_qpos(plan.robot_xy, plan.robot_yaw, C.START_HEIGHT[self.TASK])
        self._set_robot_qpos(qpos)  # the robot ends exactly on its start pose

    def _place_bucket(self, plan: BucketPlan):
        """Random yaw, root at ``bucket_xy``, lowest collision point on the floor."""
        art = only(self.bucket)
        art.set_root_pose(sapien.Pose([*plan.bucket_xy, 0.0], yaw_quat_wxyz(plan.bucket_yaw)))
        lo, _ = articulation_bounds(self.bucket)
        root = art.get_root_pose()
        art.set_root_pose(sapien.Pose(root.p - np.array([0.0, 0.0, lo[2]]), root.q))
        art.set_root_linear_velocity(np.zeros(3))
        art.set_root_angular_velocity(np.zeros(3))

    def _ball_drop_point(self) -> np.ndarray:
        """Where the ball starts. Procedural buckets: just above the bucket's top over its root, as
        the original dropped it. Real buckets: their handle may arch over the opening, so the
        ball starts inside the body, one radius below the body's top, over the body's centre."""
        if not self.is_real:
            top = articulation_bounds(self.bucket)[1][2]
            root = only(self.bucket).get_root_pose().p
            return np.array([root[0], root[1], top + BALL_RADIUS])
        lo, hi = link_world_bounds(self.body_link)
        centre = (lo + hi) / 2
        return np.array([centre[0], centre[1], hi[2] - BALL_RADIUS - BALL_DROP_CLEARANCE])

    def _settle(self) -> int:
        """Run the physics until ball and bucket rest; the robot's drives hold it still meanwhile."""
        self.agent.controller.reset()  # zero velocity targets (not the last episode's)
        art, ball = only(self.bucket), _rigid(self.ball)
        still = 0
        for step in range(1, SETTLE_MAX_STEPS + 1):
            self.scene.step()
            speed = max(np.linalg.norm(ball.linear_velocity), np.linalg.norm(art.get_root_linear_velocity()))
            still = still + 1 if speed < SETTLE_SPEED else 0
            if step >= SETTLE_MIN_STEPS and still >= SETTLE_STILL_STEPS:
                return step
        return SETTLE_MAX_STEPS

    # ------------------------------------------------------------------ success
    def ball_in_bucket(self) -> bool:
        p = (link_pose(self.body_link).inv() * sapien.Pose(self.ball_position())).p
        lo, hi = self.body_bbox
        return bool(np.all(p > lo) and np.all(p < hi))

    def _task_tracked_poses(self):
        return {"bucket": link_pose(self.bucket_root)}

    def _task_flags(self, prev, now):
        pose = now["bucket"]
        dist = float(np.linalg.norm(np.asarray(pose.p[:2])))
        tilt = tilt_of(pose)
        return {"ball_in_bucket": self.ball_in_bucket(),
                "bucket_close_to_target": dist < SUCCESS_DIST,
                "bucket_standing": tilt < SUCCESS_TILT,
                "bucket_static": is_static(prev["bucket"], pose, STATIC_MAX_V, STATIC_MAX_ANG_V),
                "dist_to_target": dist,
                "tilt": tilt}

    def _task_success_flags(self):
        return ("ball_in_bucket", "bucket_close_to_target", "bucket_standing", "bucket_static")

    def _task_masks(self):
        return [self.robot_ids]

    # ------------------------------------------------------------------ privileged access (tests, oracles)
    def bucket_pose(self) -> sapien.Pose:
        return link_pose(self.bucket_root)

    def set_bucket_pose(self, pose: sapien.Pose) -> None:
        """Teleport the bucket's root (at rest); the static check starts from the new pose."""
        art = only(self.bucket)
        art.set_root_pose(pose)
        art.set_root_linear_velocity(np.zeros(3))
        art.set_root_angular_velocity(np.zeros(3))
        art.set_qvel(np.zeros(art.dof))
        self._prev_poses = self._task_tracked_poses()

    def ball_position(self) -> np.ndarray:
        return np.asarray(only(self.ball).pose.p, float)

    def set_ball_position(self, p) -> None:
        """Put the ball's centre at ``p`` (world), at rest."""
        only(self.ball).pose = sapien.Pose(np.asarray(p, float))
        body = _rigid(self.ball)
        body.linear_velocity = np.zeros(3)
        body.angular_velocity = np.zeros(3)

    def handle_qpos(self) -> np.ndarray:
        return np.asarray(only(self.bucket).get_qpos(), float)
