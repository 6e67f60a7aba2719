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


class ObservationError(ValueError):
    """A malformed observation (wrong structure, not a missing detection)."""


REAL_KINDS = "biuf"  # numpy dtype kinds an observation array may have: bool, int, uint, float


def _real_array(value, name: str) -> np.ndarray:
    """``value`` as an array of real numbers, or :class:`ObservationError` naming ``name``."""
    try:
        arr = np.asarray(value)
    except Exception as err:  # noqa: BLE001 - whatever cannot be an array is malformed
        raise ObservationError(f"{name} is not an array ({type(value).__name__}: {err})") from None
    if arr.dtype.kind not in REAL_KINDS:
        raise ObservationError(f"{name} has dtype {arr.dtype}; allowed: bool, integer or floating-point numbers")
    return arr


def check_agent_observation(obs, task: str) -> None:
    """:func:`check_observation` for a state-only observation (``obs_mode="agent"``)."""
    if not isinstance(obs, dict) or "agent" not in obs:
        have = sorted(obs) if isinstance(obs, dict) else type(obs).__name__
        raise ObservationError(f"observation must be a dict with 'agent', got {have}")
    want = agent_layout(TASK_ARMS[task])["_size"].stop
    agent = _real_array(obs["agent"], "obs['agent']")
    if agent.shape != (want,):
        raise ObservationError(f"obs['agent'] must have shape ({want},) for {task}, got {agent.shape}")


def check_observation(obs, task: str) -> None:
    """Raise :class:`ObservationError` naming what is wrong with a challenge observation's
    structure: keys, shapes, dtypes (not its values: NaN is the policy's business)."""
    if not isinstance(obs, dict):
        raise ObservationError(f"observation must be a dict with 'agent' and 'pointcloud', got {type(obs).__name__}")
    for key in ("agent", "pointcloud"):
        if key not in obs:
            raise ObservationError(f"observation lacks key {key!r} (has {sorted(obs)}); is obs_mode 'pointcloud'?")
    pc = obs["pointcloud"]
    if not isinstance(pc, dict) or any(k not in pc for k in ("xyz", "rgb", "seg")):
        have = sorted(pc) if isinstance(pc, dict) else type(pc).__name__
        raise ObservationError(f"obs['pointcloud'] must be a dict with 'xyz', 'rgb', 'seg'; got {have}")
    check_agent_observation(obs, task)
    xyz = _real_array(pc["xyz"], "obs['pointcloud']['xyz']")
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise ObservationError(f"obs['pointcloud']['xyz'] must have shape (N, 3), got {xyz.shape}")
    n, k = len(xyz), len(TASK_SEG[task])
    for key, cols in (("rgb", 3), ("seg", k)):
        arr = _real_array(pc[key], f"obs['pointcloud'][{key!r}]")
        if arr.shape != (n, cols):
            raise ObservationError(f"obs['pointcloud'][{key!r}] must have shape ({n}, {cols}) for {task} "
                                   f"(N = {n} points in xyz), got {arr.shape}")
