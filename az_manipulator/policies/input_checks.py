"""What a policy's pipeline may see: every observation is checked, then cleaned, first.

- Structure, shapes and dtypes: :func:`~az_manipulator.obs_format.check_observation` raises
  :class:`~az_manipulator.obs_format.ObservationError` naming the field.
- Values of the agent vector: NaN, inf or beyond ``configs/observation_limits.yaml`` make the
  frame unusable; :meth:`AgentCheck.problem` names each bad entry, and the policy holds still.
  Nothing else reaches Drake (whose ``SetPositions`` aborts the process on a NaN).
- The cloud: points with a NaN / inf / far coordinate are dropped (their rgb and seg rows with
  them), coordinates become float32 and the masks bool, so perception sees finite points only.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import load_config
from ..obs_format import agent_layout, other_joint_names

MAX_NAMED = 4  # bad entries spelled out in a message; the rest are counted


@dataclass(frozen=True)
class ObservationLimits:
    max_abs_position_m: float
    max_abs_yaw_rad: float
    max_abs_joint: float
    max_abs_velocity: float
    max_abs_coord_m: float

    @classmethod
    def load(cls, name: str = "observation_limits") -> "ObservationLimits":
        return load_config(cls, name)


def agent_entry_names(arms: str) -> list[str]:
    """A readable name for every entry of ``obs['agent']``, e.g. ``other_qpos[right_panda_joint1]``."""
    names = [""] * agent_layout(arms)["_size"].stop
    joints = other_joint_names(arms)
    for field, sl in agent_layout(arms).items():
        if field == "_size":
            continue
        for j, i in enumerate(range(sl.start, sl.stop)):
            label = joints[j] if field in ("other_qpos", "other_qvel") else str(j)
            names[i] = f"{field}[{label}]"
    return names


class AgentCheck:
    """Per-entry bounds of the agent vector, and the words for what is wrong with one."""

    def __init__(self, arms: str, limits: ObservationLimits | None = None):
        limits = limits or ObservationLimits.load()
        lay = agent_layout(arms)
        bound = np.empty(lay["_size"].stop)
        for field, sl in lay.items():
            if field == "_size":
                continue
            if field.endswith("_vel") or field in ("base_yaw_rate", "other_qvel"):
                bound[sl] = limits.max_abs_velocity
            elif field == "base_yaw":
                bound[sl] = limits.max_abs_yaw_rad
            elif field == "other_qpos":
                bound[sl] = limits.max_abs_joint
            else:  # fingertip positions, base x, y
                bound[sl] = limits.max_abs_position_m
        self.bound = bound
        self.names = agent_entry_names(arms)

    def problem(self, agent: np.ndarray) -> str | None:
        """None if every entry is finite and within its bound, else which are not."""
        with np.errstate(invalid="ignore"):
            bad = np.flatnonzero(~(np.abs(agent) <= self.bound))  # NaN fails the comparison
        if bad.size == 0:
            return None
        parts = [f"obs['agent'][{i}] ({self.names[i]}) = {agent[i]:.4g}, allowed |value| <= {self.bound[i]:g}"
                 for i in bad[:MAX_NAMED]]
        more = f" and {bad.size - MAX_NAMED} more" if bad.size > MAX_NAMED else ""
        return "; ".join(parts) + more


def agent_values(obs: dict) -> np.ndarray:
    """The agent vector as float64 (float16 / int / bool inputs widened; checked shape first)."""
    with np.errstate(over="ignore"):
        return np.asarray(obs["agent"], dtype=np.float64)


def clean_pointcloud(pc: dict, max_abs_coord_m: float) -> tuple[dict, int]:
    """(cloud with float32 xyz, bool seg and only finite near points, number of points dropped).
    No copy when nothing needs changing (the common case)."""
    with np.errstate(over="ignore", invalid="ignore"):
        xyz = np.asarray(pc["xyz"], dtype=np.float32)  # float64 beyond float32 becomes inf: dropped
        # Two reductions decide the common case (NaN propagates into them and fails the test);
        # the per-point mask (3x slower at 192k points) only when some point is bad.
        all_good = len(xyz) == 0 or (xyz.min() >= -max_abs_coord_m and xyz.max() <= max_abs_coord_m)
        keep = None if all_good else np.all(np.abs(xyz) <= max_abs_coord_m, axis=1)
    seg = np.asarray(pc["seg"])
    if seg.dtype != bool:
        seg = np.nan_to_num(seg.astype(np.float64), nan=0.0) != 0  # a mask entry is a finite non-zero
    rgb = pc["rgb"]
    dropped = 0 if keep is None else int(len(keep) - np.count_nonzero(keep))
    if dropped:
        xyz, rgb, seg = xyz[keep], np.asarray(rgb)[keep], seg[keep]
    return {"xyz": xyz, "rgb": rgb, "seg": seg}, dropped
