"""The challenge observation, as both sides see it. Sim-free: policies import this.

``obs["agent"]`` layout (single arm 38 values, dual arm 68):
  for each arm (right, then left): fingertip positions of finger 1 and 2 (2 x 3), then their
  velocities (2 x 3);
  base x, y (2), base yaw (1), base x/y velocity in the world frame (2), yaw rate (1);
  qpos of the other joints (height, arm joints 1-7, fingers 1-2 of each arm), then their qvel.
``obs["pointcloud"]``: ``xyz`` (N, 3) float32 world frame, ``rgb`` (N, 3) float32 in [0, 1],
``seg`` (N, k) bool. Cabinet tasks: k = 3 [target handle, target link, robot]; PushChair and
MoveBucket: k = 1 [robot].
"""
from __future__ import annotations

import numpy as np

BASE_JOINTS = ["root_x_axis_joint", "root_y_axis_joint", "root_z_rotation_joint", "linear_actuator_height"]
ARM_JOINTS = {side: [f"{side}_panda_joint{i}" for i in range(1, 8)] + [f"{side}_panda_finger_joint{i}" for i in (1, 2)]
              for side in ("right", "left")}
SINGLE_ARM_JOINTS = BASE_JOINTS + ARM_JOINTS["right"]  # the 13-dim action order
DUAL_ARM_JOINTS = SINGLE_ARM_JOINTS + ARM_JOINTS["left"]  # the 22-dim action order

CABINET_SEG = ("handle", "target_link", "robot")
ROBOT_ONLY_SEG = ("robot",)
TASK_SEG = {"OpenCabinetDrawer": CABINET_SEG, "OpenCabinetDoor": CABINET_SEG,
            "PushChair": ROBOT_ONLY_SEG, "MoveBucket": ROBOT_ONLY_SEG}
TASK_ARMS = {"OpenCabinetDrawer": "single", "OpenCabinetDoor": "single", "PushChair": "dual", "MoveBucket": "dual"}


def joint_names(arms: str) -> list[str]:
    return SINGLE_ARM_JOINTS if arms == "single" else DUAL_ARM_JOINTS


def agent_layout(arms: str) -> dict[str, slice]:
    """Named slices into ``obs['agent']``."""
    sides = ["right"] if arms == "single" else ["right", "left"]
    out, i = {}, 0

    def take(name, n):
        nonlocal i
        out[name] = slice(i, i + n)
        i += n

    for s in sides:
        take(f"{s}_fingertip_pos", 6)
        take(f"{s}_fingertip_vel", 6)
    take("base_xy", 2)
    take("base_yaw", 1)
    take("base_xy_vel", 2)
    take("base_yaw_rate", 1)
    others = ["linear_actuator_height"] + [j for s in sides for j in ARM_JOINTS[s]]
    take("other_qpos", len(others))
    take("other_qvel", len(others))
    out["_size"] = slice(0, i)
    return out


def other_joint_names(arms: str) -> list[str]:
    sides = ["right"] if arms == "single" else ["right", "left"]
    return ["linear_actuator_height"] + [j for s in sides for j in ARM_JOINTS[s]]


def qpos_from_agent(agent: np.ndarray, arms: str) -> np.ndarray:
    """Full joint vector in action order (base x, y, yaw, height, arm joints...) from ``obs['agent']``."""
    lay = agent_layout(arms)
    base = agent[lay["base_xy"]].tolist() + agent[lay["base_yaw"]].tolist()
    return np.asarray(base + agent[lay["other_qpos"]].tolist(), dtype=np.float64)


def qvel_from_agent(agent: np.ndarray, arms: str) -> np.ndarray:
    """Joint velocities in action order; base x/y velocity in the world frame."""
    lay = agent_layout(arms)
    base = agent[lay["base_xy_vel"]].tolist() + agent[lay["base_yaw_rate"]].tolist()
    return np.asarray(base + agent[lay["other_qvel"]].tolist(), dtype=np.float64)


class ObservationError(ValueError):
    """A malformed observation (wrong structure, not a missing detection)."""


def check_observation(obs, task: str) -> None:
    """Raise :class:`ObservationError` naming what is wrong with a challenge observation."""
    if not isinstance(obs, dict):
        raise ObservationError(f"observation must be a dict with 'agent' and 'pointcloud', got {type(obs).__name__}")
    for key in ("agent", "pointcloud"):
        if key not in obs:
            raise ObservationError(f"observation lacks key {key!r} (has {sorted(obs)}); is obs_mode 'pointcloud'?")
    pc = obs["pointcloud"]
    if not isinstance(pc, dict) or any(k not in pc for k in ("xyz", "rgb", "seg")):
        raise ObservationError("obs['pointcloud'] must be a dict with 'xyz', 'rgb', 'seg'")
    n = len(pc["xyz"])
    k = len(TASK_SEG[task])
    arms = TASK_ARMS[task]
    want = agent_layout(arms)["_size"].stop
    if np.shape(obs["agent"]) != (want,):
        raise ObservationError(f"obs['agent'] must have shape ({want},) for {task}, got {np.shape(obs['agent'])}")
    if np.shape(pc["xyz"]) != (n, 3) or np.shape(pc["rgb"]) != (n, 3) or np.shape(pc["seg"]) != (n, k):
        raise ObservationError(f"pointcloud shapes must be xyz (N,3), rgb (N,3), seg (N,{k}); got "
                               f"{np.shape(pc['xyz'])}, {np.shape(pc['rgb'])}, {np.shape(pc['seg'])}")
