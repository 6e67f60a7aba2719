"""Synthetic challenge observations for the policy tests (no simulator)."""
import numpy as np

from az_manipulator.obs_format import agent_layout


def agent_vector(arms: str, base, other_qpos) -> np.ndarray:
    """The ``agent`` vector of a robot (``arms``: single | dual) standing at ``base`` = (x, y, yaw)
    with the height, arm and finger joints ``other_qpos`` and every velocity zero."""
    lay = agent_layout(arms)
    agent = np.zeros(lay["_size"].stop, np.float32)
    agent[lay["base_xy"]] = base[:2]
    agent[lay["base_yaw"]] = base[2]
    agent[lay["other_qpos"]] = other_qpos
    return agent
