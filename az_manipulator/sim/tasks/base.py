"""Shared machinery of the four challenge tasks on ManiSkill3.

A *level* (the integer passed as ``env.reset(seed=level)``) decides the object, the target, the
robot start pose and the joints' friction/damping through :meth:`ChallengeEnv._plan_level`,
which draws from its own ``numpy`` generator seeded by the level, so the same level always
gives the same episode whatever happened before. Success flags must hold for
``SUCCESS_HOLD_STEPS`` consecutive steps; then ``success`` is true and the episode terminates.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sapien
import torch
from gymnasium import spaces
from gymnasium.utils import seeding
from scipy.spatial.transform import Rotation

from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils.building.ground import build_ground
from mani_skill.utils.structs.types import SceneConfig, SimConfig

from ... import obs_format
from .. import contract as C
from ..objects.partnet import ModelError, find_urdf
from ..objects.sources import PROCEDURAL, RealModel, check_objects, check_scale, describe_objects, real_models
from ..observation import SegmentationIds, capture_pointcloud, link_entity_ids
from ..robots.mobile_panda import CAMERA_MOUNT_LINK, agent_uid, camera_local_pose
from ..single import only

OBS_MODES = ("pointcloud", "agent")
SPLITS = ("train", "test")
ROBOT_GROUND_BIT = 30  # collision group 2 bit shared by robot links and the ground
FINGERTIP_OFFSET = np.array([0.0, 0.0, 0.045])  # finger link frame -> middle of the finger pad
LEVEL_SEED_LIMIT = 2**31  # an unseeded reset draws its level from [0, this)
FLOAT32_MAX = float(np.finfo(np.float32).max)  # a state beyond this cannot be observed as float32


@dataclass(frozen=True, eq=False)
class LevelPlan:
    """What a level decides, drawn before the scene is touched (each task extends it with its
    object's placement and joint dynamics)."""
    entry: object  # the model: a procedural split entry or a RealModel
    robot_xy: np.ndarray  # base start position, world frame (m)
    robot_yaw: float  # base start heading, world frame (rad)


class ChallengeEnv(BaseEnv):
    """Base of the rebuilt challenge tasks. Subclasses implement the ``_task_*`` hooks."""

    TASK: str = ""
    SUPPORTED_OBS_MODES = ("pointcloud", "none")
    SUPPORTED_REWARD_MODES = ("sparse", "none")
    SOLVER_POSITION_ITERATIONS = 15

    def __init__(self, *args, obs_mode: str = "pointcloud", camera_size: tuple[int, int] | None = None,
                 render: bool | None = None, robot_visual: str = "light", **kwargs):
        if obs_mode not in OBS_MODES:
            raise ValueError(f"obs_mode must be one of {OBS_MODES}, got {obs_mode!r}")
        self.challenge_obs_mode = obs_mode
        self.camera_size = tuple(camera_size) if camera_size else (C.CAMERA_WIDTH, C.CAMERA_HEIGHT)
        self.arms = obs_format.TASK_ARMS[self.TASK]
        robot = agent_uid(self.arms, robot_visual)  # checks robot_visual
        self.robot_visual = robot_visual
        self.level: int | None = None
        self._plan: LevelPlan | None = None
        self._hold = 0
        self._flags: dict[str, bool] = {}
        if render is None:  # point clouds need the renderer, and so does a render_mode's camera
            render = obs_mode == "pointcloud" or kwargs.get("render_mode") is not None
        elif not render and kwargs.get("render_mode") is not None:
            raise ValueError(f"render=False cannot serve render_mode={kwargs['render_mode']!r}; "
                             "drop render=False (or pass render=True) to render the third-person camera")
        kwargs.setdefault("render_backend", "gpu" if render else "none")
        kwargs.setdefault("sim_backend", "physx_cpu")
        self._constructing = True
        super().__init__(*args, robot_uids=robot, obs_mode="pointcloud" if obs_mode == "pointcloud" else "none",
                         control_mode="challenge", **kwargs)
        self._constructing = False

    # ------------------------------------------------------------------ configuration
    @property
    def _default_sim_config(self):
        return SimConfig(sim_freq=C.SIM_FREQ, control_freq=C.POLICY_FREQ,
                         scene_config=SceneConfig(solver_position_iterations=self.SOLVER_POSITION_ITERATIONS))

    @property
    def _default_sensor_configs(self):
        if self.challenge_obs_mode != "pointcloud":
            return []
        mount = self.agent.robot.links_map[CAMERA_MOUNT_LINK]
        w, h = self.camera_size
        height = C.CAMERA_MOUNT_HEIGHT[self.TASK]
        return [CameraConfig(uid=f"base_camera_{i}", pose=camera_local_pose(height, yaw), width=w, height=h,
                             fov=C.CAMERA_FOVY, near=C.CAMERA_NEAR, far=C.CAMERA_FAR, mount=mount,
                             shader_pack="default")
                for i, yaw in enumerate(C.CAMERA_YAWS)]

    @property
    def _default_human_render_camera_configs(self):
        # Third-person view for videos: behind and above the start area, looking at the origin.
        eye, target = np.array([-2.6, 2.6, 2.2]), np.array([0.0, 0.3, 0.4])
        fwd = (target - eye) / np.linalg.norm(target - eye)
        yaw = np.arctan2(fwd[1], fwd[0])
        pitch = -np.arcsin(fwd[2])
        q = Rotation.from_euler("ZY", [yaw, pitch]).as_quat()
        return CameraConfig(uid="render_camera", pose=sapien.Pose(eye, [q[3], q[0], q[1], q[2]]),
                            width=512, height=384, fov=1.0, near=0.05, far=20, shader_pack="default")

    # ------------------------------------------------------------------ models
    def _select_models(self, models_of, what: str, split: str, model_id: str | None, model_path: str | None,
                       model_scale: float | None, objects: str | None = PROCEDURAL,
                       object_scale: float | None = None) -> None:
        """The task's models: a procedural split (``objects="procedural"``), the original objects
        (``"maniskill"``), a folder of real models, or one model folder (``model_path``, at
        ``model_scale``). ``model_id`` fixes one model of the chosen set; ``split`` applies to
        procedural objects only; ``object_scale`` overrides the real models' scale."""
        self.objects = check_objects(objects)
        scale = check_scale(object_scale)
        if model_path is not None:
            if self.objects != PROCEDURAL:
                raise ValueError("give objects= or model_path=, not both")
            if model_id is not None:
                raise ValueError("give model_id or model_path, not both")
            path = Path(model_path)
            models = [RealModel(path.name, find_urdf(path), scale if scale is not None else model_scale)]
            model_id = path.name
        elif self.objects == PROCEDURAL:
            models = models_of(split) if split in SPLITS else []
            check_model_args(split, model_id, models, what)
        else:
            models = real_models(self.objects, self.TASK, scale)
            check_model_args("train", model_id, models, what, source=describe_objects(self.objects))
        self.split, self.models = split, models
        self.fixed_model_id = model_id

    @property
    def object_label(self) -> str:
        """The object source as tables name it: the split for procedural objects."""
        return self.split if self.objects == PROCEDURAL else describe_objects(self.objects)

    # ------------------------------------------------------------------ levels
    def _plan_level(self, level: int, model_id: str | None = None) -> LevelPlan:
        """Everything the level decides (on ``model_id`` if given, else on the env's fixed model or
        the level's draw). Pure in its arguments and the env's fixed model."""
        if model_id is not None:
            valid = [m.model_id for m in self.models]
            if model_id not in valid:
                raise ValueError(f"unknown model_id {model_id!r} in reset options; valid: {valid}")
        else:
            model_id = self.fixed_model_id
        return self._task_plan(np.random.default_rng(level), model_id)

    def reset(self, seed=None, options=None):
        """``reset(seed=level)`` plays that level and seeds ``np_random`` with it (gymnasium's
        rule); ``reset()`` draws its level from ``np_random``, so ``reset(seed=s)`` followed by
        ``reset()`` repeats the same two levels every time.

        Every reset rebuilds the scene: PhysX remembers contacts in a reused scene, so a level
        played after another episode of the same model went differently (a real drawer opened
        alone, slipped after the level before it), and MoveBucket's reset settles its ball by
        stepping physics. A rebuild costs 0.2-0.35 s."""
        options = dict(options or {})
        if isinstance(seed, (list, tuple)):
            seed = seed[0]
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
            level = int(seed)
        else:
            level = int(self.np_random.integers(LEVEL_SEED_LIMIT))
        model_id = options.pop("model_id", None)
        try:
            plan = self._plan_level(level, model_id)
        except ModelError:
            # ManiSkill's constructor resets once (seed 2022) to build a scene: a model that cannot
            # serve the task fails its own episodes, not the construction of the env.
            if not self._constructing or model_id is not None or self.fixed_model_id is not None:
                raise
            plan = self._first_servable_plan(level)
        options["reconfigure"] = True  # a fresh scene: see above
        self._load_poses = None
        self.level, self._plan = level, plan
        self._unstable_reason = None
        self._last_obs_good = None
        self._probes = None  # the scene is rebuilt
        return super().reset(seed=level, options=options)

    # ------------------------------------------------------------------ scene
    def _first_servable_plan(self, level: int) -> LevelPlan:
        err = None
        for m in self.models:
            try:
                return self._plan_level(level, m.model_id)
            except ModelError as e:
                err = e
        raise err

    def _load_agent(self, options: dict):
        super()._load_agent(options, sapien.Pose(p=[0, 0, 0]))

    def _load_scene(self, options: dict):
        self.ground = build_ground(self.scene)
        # The robot's base is a dummy holonomic base and its body column reaches below the floor
        # at low heights: robot and ground must not collide (as in the original).
        self.ground.set_collision_group_bit(group=2, bit_idx=ROBOT_GROUND_BIT, bit=1)
        for link in self.agent.robot.get_links():
            link.set_collision_group_bit(group=2, bit_idx=ROBOT_GROUND_BIT, bit=1)
        self._task_load(self._plan)
        self.robot_ids = SegmentationIds(entity_ids=link_entity_ids(self.agent.robot.get_links()))

    def _initialize_episode(self, env_idx, options):
        self._restore_load_poses()
        plan = self._plan
        qpos = self.agent.start_qpos(plan.robot_xy, plan.robot_yaw, C.START_HEIGHT[self.TASK])
        self._set_robot_qpos(qpos)
        self._task_initialize(plan)
        self._hold = 0
        self._flags = {}
        self._prev_poses = self._task_tracked_poses()
        self.agent.controller.reset()
        self._refresh_link_poses()

    def _set_robot_qpos(self, qpos_action_order: np.ndarray):
        art = only(self.agent.robot)
        names = self._robot_joint_names()
        q = np.zeros(len(names))
        for name, v in zip(self.agent.joint_names, qpos_action_order):
            q[names.index(name)] = v
        art.set_qpos(q)
        art.set_qvel(np.zeros_like(q))
        art.set_qf(np.zeros_like(q))

    # ------------------------------------------------------------------ stability
    # Set by the stability check after a control step whose physics left a non-finite state:
    # the episode ends there (``info["sim_unstable"]``) and the last good observation is returned.
    _unstable_reason: str | None = None
    _last_obs_good: dict | None = None
    _probes: list | None = None
    _load_poses: dict | None = None  # articulation name -> root pose when the scene was built

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        if self._unstable_reason is not None:  # the observation check may find it after evaluate()
            info.update(sim_unstable_flags(self._unstable_reason))
            terminated = torch.ones_like(terminated)
        return obs, reward, terminated, truncated, info

    def _physics_probes(self) -> list:
        """(name, getter of its state arrays) for every articulation and dynamic body, built once
        per scene."""
        if self._probes is None:
            probes = [(name, _articulation_state(a)) for name, a in self._articulations()]
            probes += [(b.entity.name, _body_state(b)) for b in self.scene.px.get_rigid_dynamic_components()]
            self._probes = probes
        return self._probes

    def _restore_load_poses(self) -> None:
        """Every articulation's root set where the scene was built, velocities zeroed. In the
        fresh scene of every reset this only re-sets the load poses (PhysX rounds a set pose by
        up to 0.3 um, the same every time), so episodes start as they were recorded."""
        if self._load_poses is None:
            self._load_poses = {name: art.get_root_pose() for name, art in self._articulations()}
        for name, art in self._articulations():
            art.set_root_pose(self._load_poses[name])
            art.set_root_linear_velocity(np.zeros(3))
            art.set_root_angular_velocity(np.zeros(3))

    def _refresh_link_poses(self) -> None:
        """Setting joint positions leaves PhysX's link poses from before until the next step, and
        the first step then starts from a mix of old and new state (the drawer's first step
        differed in the 13th digit between two resets of one level). Setting each root pose
        again recomputes its links (PhysX moves a root by up to 0.3 um doing so; the same in
        every episode, since the roots started from their load poses)."""
        for _, art in self._articulations():
            art.set_root_pose(art.get_root_pose())

    def _articulations(self) -> list:
        links = self.scene.px.get_articulation_link_components()
        return [(a.name, a) for a in {id(lk.articulation): lk.articulation for lk in links}.values()]

    def _find_unstable_state(self) -> str | None:
        """Why the physics state is unusable (a NaN / inf, or a value float32 cannot hold), or None."""
        for name, state in self._physics_probes():
            for what, values in state().items():
                bad = ~(np.abs(np.asarray(values, np.float64)) <= FLOAT32_MAX)  # NaN fails too
                if np.any(bad):
                    return f"non-finite {what} of {name} at index {np.flatnonzero(bad).tolist()}"
        return None

    # ------------------------------------------------------------------ success
    def _after_control_step(self):
        if self._unstable_reason is None:
            self._unstable_reason = self._find_unstable_state()
        if self._unstable_reason is not None:
            self._hold = 0  # nothing in a blown-up scene counts as success
            return
        poses = self._task_tracked_poses()
        flags = self._task_flags(self._prev_poses, poses)
        self._prev_poses = poses
        self._flags = flags
        ok = all(v for k, v in flags.items() if k in self._task_success_flags())
        self._hold = self._hold + 1 if ok else 0

    def evaluate(self) -> dict:
        if not self._flags and self._unstable_reason is None:  # at reset: flags of the initial state
            poses = self._task_tracked_poses()
            self._flags = self._task_flags(poses, poses)
        out = {k: torch.tensor([bool(v)]) for k, v in self._flags.items() if isinstance(v, (bool, np.bool_))}
        out.update({k: torch.tensor([float(v)]) for k, v in self._flags.items() if not isinstance(v, (bool, np.bool_))})
        out["success"] = torch.tensor([self._hold >= C.SUCCESS_HOLD_STEPS])
        out["hold_steps"] = torch.tensor([self._hold])
        out["sim_unstable"] = torch.tensor([False])
        if self._unstable_reason is not None:
            out.update(sim_unstable_flags(self._unstable_reason))
        return out

    def compute_sparse_reward(self, obs, action, info):
        return info["success"].float()

    # ------------------------------------------------------------------ observation
    def get_obs(self, info=None, unflattened=False):
        agent = self.agent_vector()
        if self._unstable_reason is None and not np.all(np.isfinite(agent)):
            bad = np.flatnonzero(~np.isfinite(agent)).tolist()
            self._unstable_reason = f"non-finite agent observation at index {bad}"
        if self._unstable_reason is not None and self._last_obs_good is not None:
            return copy_observation(self._last_obs_good)  # never NaN to the policy
        obs = {"agent": agent}
        if self.challenge_obs_mode == "pointcloud":
            self.scene.update_render(update_sensors=True, update_human_render_cameras=False)
            cams = [s.camera._render_cameras[0] for s in self._sensors.values()]
            obs["pointcloud"] = capture_pointcloud(cams, self._task_masks())
        if self._unstable_reason is None:
            self._last_obs_good = obs
        return obs

    def _flatten_raw_obs(self, obs):
        return obs

    @property
    def single_observation_space(self):
        n_agent = obs_format.agent_layout(self.arms)["_size"].stop
        d = {"agent": spaces.Box(-np.inf, np.inf, (n_agent,), np.float32)}
        if self.challenge_obs_mode == "pointcloud":
            w, h = self.camera_size
            n = len(C.CAMERA_YAWS) * w * h
            k = len(obs_format.TASK_SEG[self.TASK])
            d["pointcloud"] = spaces.Dict({"xyz": spaces.Box(-np.inf, np.inf, (n, 3), np.float32),
                                           "rgb": spaces.Box(0.0, 1.0, (n, 3), np.float32),
                                           "seg": spaces.MultiBinary((n, k))})
        return spaces.Dict(d)

    @property
    def observation_space(self):
        return self.single_observation_space

    @property
    def metadata(self):
        """The render modes that work without a display ("human" opens a viewer window;
        "sensors" shows the cameras, which the state-only mode does not have)."""
        modes = ["rgb_array", "all"] + (["sensors"] if self.challenge_obs_mode == "pointcloud" else [])
        return {"render_modes": modes, "render_fps": C.POLICY_FREQ}

    def agent_vector(self) -> np.ndarray:
        art = only(self.agent.robot)
        names = self._robot_joint_names()
        qpos, qvel = art.get_qpos(), art.get_qvel()
        links = {name: only(lk) for name, lk in self.agent.robot.links_map.items()}
        parts = []
        sides = ["right"] if self.arms == "single" else ["right", "left"]
        for s in sides:
            pos, vel = [], []
            for f in ("leftfinger", "rightfinger"):
                lk = links[f"{s}_panda_{f}"]
                pose = lk.entity_pose
                r = pose.to_transformation_matrix()[:3, :3] @ FINGERTIP_OFFSET
                pos.append(pose.p + r)
                vel.append(lk.linear_velocity + np.cross(lk.angular_velocity, r))
            parts += [np.concatenate(pos), np.concatenate(vel)]
        ix = [names.index(n) for n in obs_format.BASE_JOINTS[:3]]
        parts += [qpos[ix[:2]], qpos[ix[2:3]], qvel[ix[:2]], qvel[ix[2:3]]]
        others = [names.index(n) for n in obs_format.other_joint_names(self.arms)]
        parts += [qpos[others], qvel[others]]
        return np.concatenate(parts).astype(np.float32)

    def _robot_joint_names(self) -> list[str]:
        return [j.name for j in self.agent.robot.get_active_joints()]

    # ------------------------------------------------------------------ privileged access
    def robot_qpos(self) -> np.ndarray:
        """Robot joints in action order (privileged: for tests and oracles only)."""
        art = only(self.agent.robot)
        names = self._robot_joint_names()
        return art.get_qpos()[[names.index(n) for n in self.agent.joint_names]].astype(np.float64)

    # ------------------------------------------------------------------ task hooks
    def _task_plan(self, rng: np.random.Generator, model_id: str | None) -> LevelPlan:
        """The level's plan on model ``model_id`` (``None``: the level draws it, see :func:`plan_model`)."""
        raise NotImplementedError

    def _task_load(self, plan: LevelPlan) -> None:
        raise NotImplementedError

    def _task_initialize(self, plan: LevelPlan) -> None:
        raise NotImplementedError

    def _task_tracked_poses(self) -> dict:
        raise NotImplementedError

    def _task_flags(self, prev: dict, now: dict) -> dict:
        raise NotImplementedError

    def _task_success_flags(self) -> tuple[str, ...]:
        raise NotImplementedError

    def _task_masks(self) -> list[SegmentationIds]:
        raise NotImplementedError


def sim_unstable_flags(reason: str) -> dict:
    """The info entries of an episode the physics blew up in."""
    return {"sim_unstable": torch.tensor([True]), "sim_unstable_reason": reason, "success": torch.tensor([False])}


def copy_observation(obs: dict) -> dict:
    return {k: copy_observation(v) if isinstance(v, dict) else np.array(v, copy=True) for k, v in obs.items()}


def _articulation_state(art):
    def state() -> dict:
        pose = art.get_root_pose()
        return {"qpos": art.get_qpos(), "qvel": art.get_qvel(), "root position": pose.p,
                "root orientation": pose.q, "root linear velocity": art.get_root_linear_velocity(),
                "root angular velocity": art.get_root_angular_velocity()}
    return state


def _body_state(body):
    def state() -> dict:
        pose = body.entity_pose
        return {"position": pose.p, "orientation": pose.q, "linear velocity": body.linear_velocity,
                "angular velocity": body.angular_velocity}
    return state


def is_static(prev: sapien.Pose, now: sapien.Pose, max_v: float, max_ang_v: float) -> bool:
    """The contract's "static": displacement and rotation over one step within max_v / max_ang_v x dt."""
    disp = np.linalg.norm(np.asarray(now.p) - np.asarray(prev.p))
    dq = (prev.inv() * now).q
    angle = 2 * np.arccos(np.clip(abs(dq[0]), 0.0, 1.0))
    return bool(disp <= max_v * C.STEP_DT and angle <= max_ang_v * C.STEP_DT)


def link_pose(link) -> sapien.Pose:
    return only(link).entity_pose


def check_model_args(split, model_id, models, what: str, source: str | None = None) -> None:
    """Shared kwarg validation of the tasks' model selection."""
    if split not in SPLITS:
        raise ValueError(f"split must be one of {SPLITS}, got {split!r}")
    valid = [m.model_id for m in models]
    if model_id is not None and model_id not in valid:
        where = f"objects {source!r}" if source else f"split {split!r}"
        raise ValueError(f"unknown {what} model_id {model_id!r} for {where}; valid: {valid}")


def plan_model(rng, models, model_id):
    """The model entry of a level: the level picks the model unless one is fixed."""
    if model_id is not None:
        return next(m for m in models if m.model_id == model_id)
    return models[int(rng.integers(len(models)))]
