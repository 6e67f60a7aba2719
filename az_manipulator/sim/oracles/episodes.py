"""Playing oracle episodes: shared by ``scripts/run_oracle.py`` and the tests."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

import az_manipulator  # noqa: F401  (registers the tasks)
from ..single import only



@dataclass
class EpisodeResult:
    level: int
    model_id: str
    target_link: str
    grasp_style: str | None
    success: bool
    steps: int
    open_fraction: float
    behavior_state: str
    failure_reason: str | None
    events: list[str] = field(default_factory=list)
    phases: list[tuple[str, int]] = field(default_factory=list)  # (phase, first step)
    wall_s: float = 0.0
    act_ms: list[float] = field(default_factory=list)  # time of each act() call


def make_env(env_name: str, split: str):
    return gym.make(env_name, obs_mode="agent", split=split)


def contact_filter_problem(unwrapped) -> str | None:
    """Why the robot could not touch the cabinet, or None. SAPIEN skips contacts between two
    shapes that share a bit of collision group 2; ManiSkill's ``disable_self_collisions`` puts
    bit 29 on every robot link, so an object that uses bit 29 too is never touched."""
    robot = {b for link in unwrapped.agent.robot.get_links() for s in only(link).collision_shapes
             for b in range(32) if s.collision_groups[2] >> b & 1}
    cabinet = {b for link in unwrapped.cabinet.get_links() for s in only(link).collision_shapes
               for b in range(32) if s.collision_groups[2] >> b & 1}
    shared = sorted(robot & cabinet)
    if not shared:
        return None
    return (f"robot and cabinet share collision-group-2 bit(s) {shared}: SAPIEN ignores every contact between "
            "them, so the gripper passes through the handle (fix: az_manipulator/sim/objects/builder.py "
            "SELF_COLLISION_BIT must not be 29, which ManiSkill's disable_self_collisions uses)")


def checked_action(action, shape: tuple[int, ...]) -> np.ndarray:
    """The oracle acts only through the task's normal action: the right shape, finite, in [-1, 1]."""
    a = np.asarray(action, np.float32)
    if a.shape != shape or not np.all(np.isfinite(a)) or np.any(np.abs(a) > 1.0):
        raise ValueError(f"oracle action outside the action space {shape} x [-1, 1]: {a}")
    return a


def run_episode(env, oracle, level: int) -> EpisodeResult:
    """One episode at ``level`` with the evaluator's call order: reset, bind_env, reset, act..."""
    start = time.perf_counter()
    obs, info = env.reset(seed=level)
    u = env.unwrapped
    oracle.bind_env(u)
    oracle.reset()
    phases: list[tuple[str, int]] = []
    steps = 0
    done = False
    act_ms = []
    while not done:
        t = time.perf_counter()
        action = oracle.act(obs)
        act_ms.append((time.perf_counter() - t) * 1e3)
        if not phases or phases[-1][0] != oracle.behavior_state:
            phases.append((oracle.behavior_state, steps))
        obs, _, terminated, truncated, info = env.step(checked_action(action, env.action_space.shape))
        steps += 1
        done = terminated or truncated
    grasp = oracle.plan.grasp
    return EpisodeResult(level=level, model_id=str(info["model_id"]), target_link=u.target_link.name,
                         grasp_style=grasp.style if grasp else None, success=bool(info["success"]), steps=steps,
                         open_fraction=float(info["open_fraction"]), behavior_state=oracle.behavior_state,
                         failure_reason=oracle.failure_reason, events=list(oracle.events), phases=phases,
                         wall_s=time.perf_counter() - start, act_ms=act_ms)
