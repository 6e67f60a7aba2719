"""``az-manipulator record``: run short scripted episodes and save observation fixtures.

Simulation side (imports the simulator); the perception tests replay the files without it.
Each episode becomes one ``tests/data/<task>__<split>__<model>[__link<i>]__level<n>.npz``
(format: :mod:`az_manipulator.perception.fixtures`). With real objects (``--objects maniskill``
or a folder of PartNet-Mobility models) every model is recorded once, at level = its index,
``<split>`` reads ``maniskill`` or ``real-<folder>``, and a cabinet's handle truth comes from the
URDF's handle visuals (``handle_style`` "real", ``hinge_side`` None) instead of the generator.

What an episode holds:

* cabinets: ``approach`` frames with the robot base moved (teleported, then one zero-action
  step renders the view) along the straight line from its start pose to a pre-grasp pose
  facing the handle, so a handle accumulator sees the handle from changing viewpoints; then
  ``open`` frames from a pose further back, first with the target closed and then with the
  target joint set partly open through the privileged ``set_target_qpos``;
* chairs and buckets: ``approach`` frames from the start pose towards the object.

Ground truth per frame (world frame, metres, radians). Chairs: ``chair_root_pose``,
``chair_centre`` (root xy: the column axis), ``chair_heading``, ``seat_pose``,
``backrest_pose``, ``chair_qpos``. Buckets: ``bucket_root_pose``, ``rim_height`` (world z of
the rim top), ``rim_centre``, ``rim_radius``, ``rim_thickness``, ``graspable``,
``ball_position``, ``handle_qpos``. Both: ``robot_qpos``, ``camera_poses``. Cabinets: ``robot_qpos`` (action
order), ``target_link_pose`` (4x4), ``joint_pose`` (4x4 global joint pose; SAPIEN's joint axis
is its local x, so ``hinge_axis`` = its first column and ``hinge_point`` its origin),
``joint_qpos``, ``joint_offset`` (qpos - lower: drawer displacement in m or door angle in rad),
``open_fraction``, ``handle_centroid`` (volume-weighted centroid of the handle parts),
``handle_pose`` (the link's orientation at that centroid),
``handle_surface`` (points sampled on the handle parts' surfaces), ``front_normal`` (outward
normal of the door/drawer front), ``front_centre`` and ``camera_poses`` (3 x 4x4, OpenGL
camera -> world).
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..planar import wrap_angle
from ..perception.fixtures import DATA_DIR, XYZ_RANGE_M, Frame, fixture_name, save_fixture
from .single import only

TASK_ENV_IDS = {"OpenCabinetDrawer": "OpenCabinetDrawer-v0", "OpenCabinetDoor": "OpenCabinetDoor-v0",
                "PushChair": "PushChair-v0", "MoveBucket": "MoveBucket-v0"}
CABINET_KIND = {"OpenCabinetDrawer": "drawer", "OpenCabinetDoor": "door"}
HANDLE_SURFACE_SAMPLES = 256


@dataclass(frozen=True)
class RecordOptions:
    out_dir: Path = DATA_DIR
    n_points: int = 8000  # frame size after downsampling (more when the masks alone hold more)
    approach_frames: int = 5
    pregrasp_distance_m: float = 0.7  # base centre to handle, horizontally, at the last approach frame
    open_view_distance_m: float = 1.25  # base centre to the closed front, for the open frames
    drawer_open_fractions: tuple[float, ...] = (0.1, 0.3, 0.6, 0.9)
    door_open_angles_rad: tuple[float, ...] = (0.15, 0.35, 0.7, 1.2)
    chair_standoff_m: float = 1.6  # chairs: base centre to the chair's root, second frame
    bucket_standoff_m: float = 0.6  # buckets: the same, closer (the robot starts 0.6-0.8 m away)
    chair_around_distance_m: float = 1.6  # third and fourth frames: this far, turned about the object
    bucket_around_distance_m: float = 1.0
    around_angle_rad: float = 0.9
    seed: int = 0
    camera_size: tuple[int, int] | None = None  # None: the challenge's 400x160 (smaller for tests)


# ------------------------------------------------------------------------------ small helpers
def pose_matrix(pose) -> np.ndarray:
    """4x4 matrix from a sapien.Pose, a ManiSkill Pose, a 4x4 array or (p, q wxyz)."""
    if isinstance(pose, np.ndarray) and pose.shape == (4, 4):
        return pose.astype(np.float64)
    if hasattr(pose, "raw_pose"):  # ManiSkill batched Pose
        raw = np.asarray(pose.raw_pose.detach().cpu().numpy() if hasattr(pose.raw_pose, "cpu") else pose.raw_pose)
        raw = raw.reshape(-1, 7)[0]
        p, q = raw[:3], raw[3:]
    elif hasattr(pose, "p") and hasattr(pose, "q"):
        p, q = np.asarray(pose.p, float).reshape(3), np.asarray(pose.q, float).reshape(4)
    else:
        p, q = np.asarray(pose[0], float), np.asarray(pose[1], float)
    from .objects.spec import Pose

    return Pose(tuple(map(float, p)), tuple(map(float, q))).matrix()


def compact_pointcloud(pc: dict, n_points: int, rng: np.random.Generator, centre: np.ndarray,
                       robot_mask: int | None, max_robot_points: int = 4000, keep_objects: bool = False,
                       ground_z_m: float = 0.01) -> dict:
    """A small copy of a challenge point cloud.

    Kept whole: every point of the masks other than the robot's, and with ``keep_objects``
    (PushChair, MoveBucket: no object masks) every unmasked point above the floor. The robot
    mask (column ``robot_mask``) keeps a random ``max_robot_points`` (all of them in the cabinet
    tasks, where it is ~3000; the dual-arm robot seen from 2 m fills up to 60000 pixels). The
    rest (floor, scenery) fills up to ``n_points``. Points farther than the fixture encoding
    reaches from ``centre`` (far floor: the cameras see up to 10 m) are dropped first.
    """
    xyz, seg = pc["xyz"], pc["seg"]
    keep = np.all(np.isfinite(xyz), axis=1) & np.all(np.abs(xyz - centre) < 0.98 * XYZ_RANGE_M, axis=1)
    is_robot = seg[:, robot_mask] if robot_mask is not None else np.zeros(len(seg), bool)
    others = np.delete(seg, robot_mask, axis=1) if robot_mask is not None else seg
    whole = others.any(axis=1)
    if keep_objects:
        whole |= ~seg.any(axis=1) & (xyz[:, 2] > ground_z_m)
    whole_idx = np.flatnonzero(keep & whole)
    robot_idx = np.flatnonzero(keep & is_robot & ~whole)
    if len(robot_idx) > max_robot_points:
        robot_idx = rng.choice(robot_idx, max_robot_points, replace=False)
    rest = np.flatnonzero(keep & ~whole & ~is_robot)
    n_rest = int(np.clip(n_points - len(whole_idx) - len(robot_idx), 0, len(rest)))
    chosen = np.sort(np.concatenate([whole_idx, robot_idx, rng.choice(rest, n_rest, replace=False)]))
    return {"xyz": xyz[chosen], "rgb": pc["rgb"][chosen], "seg": seg[chosen]}


def zero_action(env) -> np.ndarray:
    return np.zeros(env.action_space.shape, np.float32)


def teleport_base(env, xy, yaw: float) -> None:
    """Put the robot base at (x, y, yaw), other joints unchanged, velocities zero (privileged)."""
    u = env.unwrapped
    q = u.robot_qpos()
    q[0], q[1], q[2] = float(xy[0]), float(xy[1]), float(yaw)
    u._set_robot_qpos(q)
    u.agent.controller.reset()


def camera_poses(env) -> np.ndarray:
    u = env.unwrapped
    return np.stack([np.asarray(s.camera._render_cameras[0].get_model_matrix(), np.float64)
                     for s in u._sensors.values()])


def base_path(start_xy, start_yaw: float, goal_xy, goal_yaw: float, n: int) -> list[tuple[np.ndarray, float]]:
    """``n`` base poses from start to goal (straight line, yaw turning the short way)."""
    out = []
    d_yaw = wrap_angle(goal_yaw - start_yaw)
    for t in np.linspace(0.0, 1.0, n):
        out.append((np.asarray(start_xy) + t * (np.asarray(goal_xy) - np.asarray(start_xy)), start_yaw + t * d_yaw))
    return out


# ------------------------------------------------------------------------------ cabinets
class CabinetTruth:
    """Ground truth of a cabinet target: handle and front in the target link's frame (from the
    generator's spec, or from a real model's URDF) and the live link poses."""

    def __init__(self, env, centroid_link, surface_link, bounds_link, front_centre_link, front_normal_link,
                 handle_style: str, hinge_side: str | None):
        self.env = env
        self.centroid_link = np.asarray(centroid_link, float)
        self.surface_link = np.asarray(surface_link, float)
        self.handle_lo_link, self.handle_hi_link = np.asarray(bounds_link, float)
        self.front_centre_link = np.asarray(front_centre_link, float)
        self.front_normal_link = np.asarray(front_normal_link, float)
        self.handle_style, self.hinge_side = handle_style, hinge_side

    @classmethod
    def from_spec(cls, env, spec) -> "CabinetTruth":
        """Our procedural cabinets: the spec's handle parts; the front faces the link's -x."""
        import trimesh

        from .objects.export import part_mesh

        u = env.unwrapped
        link_spec = spec.link(u.target_link.name)
        handle = [p for p in link_spec.parts if "handle" in p.name]
        front = [p for p in link_spec.parts if p.name in ("drawer_front", "door_panel")]
        if not handle:
            raise ValueError(f"{u.model_id}: target link {link_spec.name} has no handle parts")
        meshes = [part_mesh(p) for p in handle]  # link frame
        vol = np.array([m.volume for m in meshes])
        centroid = (vol[:, None] * np.array([m.center_mass for m in meshes])).sum(0) / vol.sum()
        merged = trimesh.util.concatenate(meshes)
        surface, _ = trimesh.sample.sample_surface(merged, HANDLE_SURFACE_SAMPLES, seed=0)
        return cls(env, centroid, surface, merged.bounds, np.asarray(front[0].pose.p) if front else np.zeros(3),
                   [-1.0, 0.0, 0.0], spec.meta["handle_styles"][link_spec.name],
                   spec.meta.get("hinge_sides", {}).get(link_spec.name))

    @classmethod
    def from_urdf(cls, env, entry) -> "CabinetTruth":
        """A real model (``entry``: its RealModel): the URDF's handle visuals of the target link
        (:func:`handle_truth`). The front is the world's -x at reset, where every target is
        closed and the loader turns cabinets to face -x, carried into the link's frame."""
        from .objects.partnet import handle_truth, read_urdf

        u = env.unwrapped
        rot = pose_matrix(only(u.target_link).entity_pose)[:3, :3]
        normal = rot.T @ np.array([-1.0, 0.0, 0.0])
        h = handle_truth(read_urdf(entry.urdf), u.target_link.name, entry.scale, HANDLE_SURFACE_SAMPLES,
                         front_normal=normal)
        return cls(env, h.centroid, h.surface, h.bounds, h.front_centre, normal, "real", None)

    def link_pose(self) -> np.ndarray:
        return pose_matrix(only(self.env.unwrapped.target_link).entity_pose)

    def handle_pose(self, link_pose: np.ndarray) -> np.ndarray:
        """The handle's frame: the link's orientation, origin at the handle centroid (the
        handle is a visual part of its link, with no frame of its own)."""
        m = link_pose.copy()
        m[:3, 3] = link_pose[:3, :3] @ self.centroid_link + link_pose[:3, 3]
        return m

    def handle_centroid(self) -> np.ndarray:
        m = self.link_pose()
        return m[:3, :3] @ self.centroid_link + m[:3, 3]

    def frame(self) -> dict:
        u = self.env.unwrapped
        m = self.link_pose()
        joint = pose_matrix(u.target_joint.get_global_pose())
        lo, _ = u.target_limits
        q = u.target_qpos()
        return {
            "robot_qpos": u.robot_qpos(),
            "target_link_pose": m,
            "joint_pose": joint,
            "hinge_axis": joint[:3, 0],
            "hinge_point": joint[:3, 3],
            "joint_qpos": np.float64(q),
            "joint_offset": np.float64(q - lo),
            "open_fraction": np.float64(u.open_fraction()),
            "handle_centroid": m[:3, :3] @ self.centroid_link + m[:3, 3],
            "handle_pose": self.handle_pose(m),
            "handle_surface": (self.surface_link @ m[:3, :3].T + m[:3, 3]).astype(np.float32),
            "front_normal": m[:3, :3] @ self.front_normal_link,
            "front_centre": m[:3, :3] @ self.front_centre_link + m[:3, 3],
            "camera_poses": camera_poses(self.env),
        }


def record_cabinet_episode(env, task: str, split: str, entry, link_index: int, level: int,
                           opts: RecordOptions) -> tuple[dict, list[Frame]]:
    """One cabinet episode on ``entry`` (a procedural entry or a RealModel); ``split`` is the
    object label the fixture's meta carries."""
    from .objects import splits
    from .objects.sources import RealModel

    u = env.unwrapped
    u.fixed_model_id = entry.model_id
    u.fixed_link_index = link_index
    rng = np.random.default_rng([opts.seed, level, link_index])
    obs, info = env.reset(seed=level)
    truth = (CabinetTruth.from_urdf(env, entry) if isinstance(entry, RealModel)
             else CabinetTruth.from_spec(env, splits.generate(entry)))
    frames: list[Frame] = []
    step = 0

    def grab(kind: str, obs) -> None:
        t = truth.frame()
        pc = compact_pointcloud(obs["pointcloud"], opts.n_points, rng, centre=t["robot_qpos"][:3] * [1, 1, 0],
                                robot_mask=2)
        frames.append(Frame(kind, step, {"agent": obs["agent"], "pointcloud": pc}, t))

    grab("approach", obs)
    hc = truth.handle_centroid()
    normal = truth.frame()["front_normal"]
    facing = float(np.arctan2(-normal[1], -normal[0]))
    q0 = u.robot_qpos()
    goal = hc[:2] + opts.pregrasp_distance_m * normal[:2] / np.linalg.norm(normal[:2])
    for xy, yaw in base_path(q0[:2], q0[2], goal, facing, opts.approach_frames)[1:]:
        teleport_base(env, xy, yaw)
        obs, *_ = env.step(zero_action(env))
        step += 1
        grab("approach", obs)

    # Open frames: the front's centre seen from further back, so a swinging door misses the robot.
    fc = truth.frame()["front_centre"]
    view = fc[:2] + opts.open_view_distance_m * normal[:2] / np.linalg.norm(normal[:2])
    teleport_base(env, view, facing)
    lo, hi = u.target_limits
    values = [lo] + ([lo + f * (hi - lo) for f in opts.drawer_open_fractions] if task == "OpenCabinetDrawer"
                     else [min(lo + a, hi) for a in opts.door_open_angles_rad])
    for v in values:
        u.set_target_qpos(float(v))
        obs, *_ = env.step(zero_action(env))
        step += 1
        grab("open", obs)

    meta = {"task": task, "split": split, "model_id": entry.model_id, "level": int(level),
            "link_index": int(link_index), "target_link": u.target_link.name,
            "joint_type": "prismatic" if task == "OpenCabinetDrawer" else "revolute",
            "joint_limits": [float(lo), float(hi)], "handle_style": truth.handle_style,
            "hinge_side": truth.hinge_side, "seg": ["handle", "target_link", "robot"],
            "handle_bounds_link": [truth.handle_lo_link.tolist(), truth.handle_hi_link.tolist()],
            "units": "metres, radians; poses 4x4 world frame"}
    return meta, frames


def record_cabinets(task: str, split: str, max_models: int, opts: RecordOptions, log) -> list[Path]:
    import gymnasium as gym

    from .objects import splits

    kind = CABINET_KIND[task]
    entries = splits.cabinet_models(kind, split)[:max_models]
    env = gym.make(TASK_ENV_IDS[task], split=split, **_camera_kwargs(opts))
    paths = []
    try:
        for k, entry in enumerate(entries):
            level = k
            link_index = level % entry.num_target_links
            t0 = time.time()
            meta, frames = record_cabinet_episode(env, task, split, entry, link_index, level, opts)
            path = save_fixture(opts.out_dir / fixture_name(task, split, entry.model_id, link_index, level),
                                meta, frames)
            paths.append(path)
            log(f"{path.name}: {len(frames)} frames, {path.stat().st_size / 1e3:.0f} kB, {time.time() - t0:.1f} s")
    finally:
        env.close()
    return paths


# ------------------------------------------------------------------------------ chairs, buckets
OBJECT_KIND = {"PushChair": "chair", "MoveBucket": "bucket"}


def _json_safe(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, (str, int, float, bool)) or v is None:
            out[k] = v
        elif isinstance(v, np.generic):
            out[k] = v.item()
        elif isinstance(v, (list, tuple)):
            try:
                out[k] = np.asarray(v, dtype=float).tolist()
            except (TypeError, ValueError):
                out[k] = [str(x) for x in v]
    return out


def chair_truth(env) -> dict:
    """Chair root pose (its origin is on the column axis at floor level: the chair's centre),
    the seat's heading (world yaw of the direction it faces), seat and backrest link poses."""
    u = env.unwrapped
    root = pose_matrix(u.chair_pose())
    out = {"robot_qpos": u.robot_qpos(), "chair_root_pose": root,
           "chair_centre": np.array([root[0, 3], root[1, 3], 0.0]),
           "chair_heading": np.float64(u.chair_front_yaw()), "chair_qpos": u.chair_qpos(),
           "seat_pose": pose_matrix(only(u.seat_link).entity_pose), "camera_poses": camera_poses(env)}
    back = u.chair_meta.get("backrest_link")
    if back in u.chair.links_map:
        out["backrest_pose"] = pose_matrix(only(u.chair.links_map[back]).entity_pose)
    return out


def bucket_truth(env) -> dict:
    """Bucket root pose (origin at the bottom centre), rim height in the world (root height plus
    the generator's rim height, the bucket standing upright), rim thickness (radial, inner wall
    face to the lip's outer edge), the rim's middle radius and centre, the generator's graspable flag."""
    u = env.unwrapped
    root = pose_matrix(u.bucket_pose())
    meta = u.bucket_meta
    out = {"robot_qpos": u.robot_qpos(), "bucket_root_pose": root, "ball_position": u.ball_position(),
           "handle_qpos": u.handle_qpos(), "camera_poses": camera_poses(env)}
    if u.rim_height is not None:
        top = root[:3, 3] + u.rim_height * root[:3, 2]
        out["rim_height"] = np.float64(top[2])
        out["rim_centre"] = top
    if u.rim_thickness is not None:
        out["rim_thickness"] = np.float64(u.rim_thickness)
        if "inner_radius_top" in meta:
            out["rim_radius"] = np.float64(meta["inner_radius_top"] + u.rim_thickness / 2)
    if u.rim_graspable is not None:
        out["graspable"] = np.bool_(u.rim_graspable)
    return out


def object_viewpoints(q0, obj_xy, task: str, opts: RecordOptions) -> list[tuple[np.ndarray, float]]:
    """Base poses facing the object: the start, one on the start side at ``*_standoff_m``, and
    two at ``around_distance_m`` turned +-``around_angle_rad`` about the object from the start side."""
    start_dir = q0[:2] - obj_xy
    phi = float(np.arctan2(start_dir[1], start_dir[0]))
    standoff = opts.chair_standoff_m if task == "PushChair" else opts.bucket_standoff_m
    far = opts.chair_around_distance_m if task == "PushChair" else opts.bucket_around_distance_m
    poses = [(np.asarray(q0[:2], float), float(q0[2]))]
    for dist, ang in ((standoff, 0.0), (far, opts.around_angle_rad), (far, -opts.around_angle_rad)):
        a = phi + ang
        xy = obj_xy + dist * np.array([np.cos(a), np.sin(a)])
        poses.append((xy, wrap_angle(a + np.pi)))
    return poses


def record_object_episode(env, task: str, split: str, entry, level: int, opts: RecordOptions):
    u = env.unwrapped
    u.fixed_model_id = entry.model_id
    rng = np.random.default_rng([opts.seed, level])
    obs, info = env.reset(seed=level)
    truth = (lambda: chair_truth(env)) if task == "PushChair" else (lambda: bucket_truth(env))
    frames: list[Frame] = []
    t0 = truth()
    root = t0["chair_root_pose"] if task == "PushChair" else t0["bucket_root_pose"]
    q0 = u.robot_qpos()
    for i, (xy, yaw) in enumerate(object_viewpoints(q0, root[:2, 3], task, opts)):
        if i > 0:
            teleport_base(env, xy, yaw)
            obs, *_ = env.step(zero_action(env))
        t = truth()
        pc = compact_pointcloud(obs["pointcloud"], opts.n_points, rng, centre=t["robot_qpos"][:3] * [1, 1, 0],
                                robot_mask=0, keep_objects=True)
        frames.append(Frame("approach" if i < 2 else "around", i, {"agent": obs["agent"], "pointcloud": pc}, t))
    obj_meta = u.chair_meta if task == "PushChair" else u.bucket_meta
    meta = {"task": task, "split": split, "model_id": entry.model_id, "level": int(level), "seg": ["robot"],
            "object_meta": _json_safe(obj_meta), "units": "metres, radians; poses 4x4 world frame"}
    return meta, frames


def record_objects(task: str, split: str, max_models: int, opts: RecordOptions, log) -> list[Path]:
    import gymnasium as gym

    from .objects import dual_arm_splits

    entries = dual_arm_splits.dual_models(OBJECT_KIND[task], split)[:max_models]
    env = gym.make(TASK_ENV_IDS[task], split=split, **_camera_kwargs(opts))
    paths = []
    try:
        for level, entry in enumerate(entries):
            t0 = time.time()
            meta, frames = record_object_episode(env, task, split, entry, level, opts)
            path = save_fixture(opts.out_dir / fixture_name(task, split, entry.model_id, None, level), meta, frames)
            paths.append(path)
            log(f"{path.name}: {len(frames)} frames, {path.stat().st_size / 1e3:.0f} kB, {time.time() - t0:.1f} s")
    finally:
        env.close()
    return paths


# ------------------------------------------------------------------------------ real objects
def _camera_kwargs(opts: RecordOptions) -> dict:
    return {"camera_size": tuple(opts.camera_size)} if opts.camera_size else {}


def real_file_label(objects: str) -> str:
    """The object label of a non-procedural source as a file name part: ``real-<folder>`` or
    ``maniskill`` (it takes the split's place in the fixture name)."""
    from .objects.sources import describe_objects

    return describe_objects(objects).replace(":", "-")


def record_real(task: str, objects: str, object_scale: float | None, opts: RecordOptions, log) -> list[Path]:
    """One episode per model of a real source (``objects`` as ``check_objects`` returns it), the
    level being the model's index in the source (cabinets: target ``level % targets``). A model
    that cannot serve the task (no target) is skipped with its reason, the others recorded."""
    import gymnasium as gym

    from .objects.partnet import ModelError
    from .objects.sources import describe_objects, object_env_kwargs

    env = gym.make(TASK_ENV_IDS[task], **object_env_kwargs(objects, "train", object_scale), **_camera_kwargs(opts))
    label, file_label = describe_objects(objects), real_file_label(objects)
    paths = []
    try:
        u = env.unwrapped
        for level, entry in enumerate(u.models):
            t0 = time.time()
            try:
                if task in CABINET_KIND:
                    link_index = level % len(u._real_targets(entry))
                    meta, frames = record_cabinet_episode(env, task, label, entry, link_index, level, opts)
                else:
                    link_index = None
                    meta, frames = record_object_episode(env, task, label, entry, level, opts)
            except ModelError as err:
                log(f"{task} {entry.model_id}: skipped, {err}")
                continue
            name = fixture_name(task, file_label, entry.model_id, link_index, level)
            path = save_fixture(opts.out_dir / name, {**meta, "objects": label, "scale": entry.scale}, frames)
            paths.append(path)
            log(f"{path.name}: {len(frames)} frames, {path.stat().st_size / 1e3:.0f} kB, {time.time() - t0:.1f} s")
    finally:
        env.close()
    return paths


# ------------------------------------------------------------------------------ command line
def build_parser() -> argparse.ArgumentParser:
    from ..evaluation.cli import camera_size_arg, positive_scale_arg

    p = argparse.ArgumentParser(prog="az-manipulator record", description=__doc__.split("\n\n")[0])
    p.add_argument("--tasks", nargs="+", default=None, choices=list(TASK_ENV_IDS),
                   help="tasks to record (default: all four; with --objects DIR, name the folder's task)")
    p.add_argument("--splits", nargs="+", default=["train", "test"], choices=["train", "test"],
                   help="splits of the procedural objects (ignored with other --objects)")
    p.add_argument("--max-models", type=int, nargs=2, default=(4, 10), metavar=("TRAIN", "TEST"),
                   help="cabinets: models recorded per split (one episode each); chairs/buckets: levels "
                        "(procedural objects; real objects record every model once)")
    p.add_argument("--objects", default="procedural", metavar="SOURCE",
                   help="procedural (default), maniskill (the original challenge's training objects from "
                        "ManiSkill3's download) or a folder DIR of PartNet-Mobility model folders: one episode "
                        "per model, level = the model's index, the model id in the file name")
    p.add_argument("--object-scale", type=positive_scale_arg, default=None, metavar="S",
                   help="scale of real models (default: the original challenge's mean scale of the task)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default tests/data; required with real objects, whose "
                        "fixtures must not land in the repository)")
    p.add_argument("--points", type=int, default=RecordOptions.n_points, help="points kept per frame")
    p.add_argument("--camera-size", type=camera_size_arg, default=None, metavar="WxH",
                   help="camera resolution, for tests (default: the challenge's 400x160)")
    p.add_argument("--seed", type=int, default=0)
    return p


def main(argv=None) -> int:
    from .objects.sources import PROCEDURAL, ObjectSourceError, check_object_source

    parser = build_parser()
    args = parser.parse_args(argv)
    tasks = args.tasks or list(TASK_ENV_IDS)
    try:
        objects = check_object_source(args.objects, [TASK_ENV_IDS[t] for t in tasks], args.object_scale)
    except ObjectSourceError as err:
        parser.error(str(err))
    real = objects != PROCEDURAL
    if real and args.out is None:
        parser.error("--out is required with real objects (their fixtures must not land in tests/data)")
    if real and args.tasks is None and objects != "maniskill":
        parser.error(f"--objects {args.objects}: name the task of its models with --tasks")
    out_dir = args.out if args.out is not None else DATA_DIR
    opts = RecordOptions(out_dir=out_dir, n_points=args.points, seed=args.seed, camera_size=args.camera_size)

    def log(msg: str) -> None:
        print(msg, flush=True)

    total = 0
    for task in tasks:
        if real:
            total += len(record_real(task, objects, args.object_scale, opts, log))
            continue
        for split in args.splits:
            n = args.max_models[0] if split == "train" else args.max_models[1]
            if task in CABINET_KIND:
                paths = record_cabinets(task, split, n, opts, log)
            else:
                paths = record_objects(task, split, n, opts, log)
            total += len(paths)
    size = sum(p.stat().st_size for p in Path(opts.out_dir).glob("*.npz")) / 1e6
    print(f"recorded {total} episodes; {opts.out_dir} holds {size:.1f} MB of fixtures")
    return 0

if __name__ == "__main__":
    sys.exit(main())
