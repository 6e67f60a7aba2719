"""Which envs can be evaluated, and how a worker makes one.

An env id is a registered gymnasium id (``OpenCabinetDrawer-v0``) or ``module:Id``, where
importing ``module`` registers ``Id`` (gymnasium's own convention; tests use it for fakes).
"""
from __future__ import annotations

import importlib
import importlib.util

SPLITS = ("train", "test")
ROBOT_VISUALS = ("light", "full")  # the tasks' robot_visual kwarg (sim.robots.urdf), named without the simulator


class EnvSpecError(ValueError):
    pass


def task_ids() -> tuple[str, ...]:
    from az_manipulator import TASK_IDS

    return TASK_IDS


def short_name(env_id: str) -> str:
    """``module:Id`` -> ``Id``: the name policies, tables and file names see."""
    return env_id.split(":", 1)[-1]


def expand_env_args(values: list[str]) -> list[str]:
    out: list[str] = []
    for value in values:
        for item in (v.strip() for v in value.split(",")):
            if not item:
                continue
            for env_id in (task_ids() if item == "all" else (item,)):
                if env_id not in out:
                    out.append(env_id)
    if not out:
        raise EnvSpecError("--env names no env")
    return out


def check_env_id(env_id: str) -> None:
    """Raise :class:`EnvSpecError` unless ``env_id`` is registered and its task module exists,
    without importing the simulator."""
    import gymnasium as gym

    if ":" in env_id:
        module = env_id.split(":", 1)[0]
        try:
            importlib.import_module(module)
        except Exception as err:  # noqa: BLE001 - any failure to import names a bad --env
            raise EnvSpecError(f"unknown env {env_id!r}: cannot import {module!r} ({err})") from None
    name = short_name(env_id)
    if name not in gym.registry:
        known = ", ".join(task_ids())
        raise EnvSpecError(f"unknown env {env_id!r}; choose from {known}, or all")
    # Our lazily registered tasks name their class in kwargs; a task still being written
    # is registered but has no module yet.
    env_class = (gym.registry[name].kwargs or {}).get("env_class")
    if isinstance(env_class, str) and ":" in env_class:
        module = env_class.split(":", 1)[0]
        try:
            found = importlib.util.find_spec(module) is not None
        except ImportError:
            found = False
        if not found:
            raise EnvSpecError(f"env {env_id!r} is registered but its task module {module!r} does not exist yet")


def make_env(env_id: str, split: str, obs_mode: str, camera_size: tuple[int, int] | None, render: bool,
             objects: str | None = None, object_scale: float | None = None, robot_visual: str | None = None):
    """The env of one task; ``objects`` other than procedural replace the split (real models)."""
    import gymnasium as gym

    if ":" in env_id:
        importlib.import_module(env_id.split(":", 1)[0])
    from ..sim.objects.sources import object_env_kwargs

    kwargs = dict(obs_mode=obs_mode, **object_env_kwargs(objects, split, object_scale))
    if camera_size is not None:
        kwargs["camera_size"] = tuple(camera_size)
    if render and obs_mode == "agent":  # point-cloud envs render anyway
        kwargs["render"] = True
    if robot_visual is not None:  # else the task's default (light); fakes in tests take no such kwarg
        kwargs["robot_visual"] = robot_visual
    return gym.make(short_name(env_id), **kwargs)
