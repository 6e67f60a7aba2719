"""One episode: reset at a level, step the policy until the task ends, return a record.

Every failure is caught and described in the record (``error``), so a broken policy or
simulator costs one episode, not the run. ``error.where`` tells the worker what to rebuild:
the env after a simulator exception, the policy after a policy exception.
"""
from __future__ import annotations

import time
import traceback

import numpy as np

from .envs import short_name
from .policy_loading import json_safe
from .video import frame_from_env

DEFAULT_MAX_STEPS = 200  # the contract; the env's TimeLimit normally ends the episode first
# info entries that describe the episode rather than evaluate it
BOOKKEEPING_KEYS = ("elapsed_steps", "level", "model_id", "target_index", "reconfigure")

SIMULATOR_PHASES = ("env_reset", "env_step")
TASK_OBJECT_KEYS = ("objects", "model", "object_scale")  # a task on real objects carries these
POLICY_PHASES = ("policy_reset", "act")


class InvalidAction(ValueError):
    pass


class SimulatorUnstable(RuntimeError):
    """The env ended the episode because its physics produced a non-finite state."""


def check_action(action, shape: tuple[int, ...]) -> np.ndarray:
    try:
        a = np.asarray(action, dtype=np.float32)
    except (TypeError, ValueError) as err:
        raise InvalidAction(f"action is not a numeric array ({type(action).__name__}: {err})") from None
    if a.shape != tuple(shape):
        raise InvalidAction(f"action has shape {a.shape}, the task expects {tuple(shape)}")
    if not np.all(np.isfinite(a)):
        bad = np.flatnonzero(~np.isfinite(a)).tolist()
        raise InvalidAction(f"action contains NaN or infinite values at indices {bad}")
    return a


def flags_of(info: dict) -> dict:
    """Every evaluation flag and number in ``info`` (bools stay bools)."""
    out = {}
    for key, value in info.items():
        if key in BOOKKEEPING_KEYS:
            continue
        if isinstance(value, (bool, np.bool_)):
            out[key] = bool(value)
        elif isinstance(value, (int, float, np.integer, np.floating)):
            v = float(value)
            out[key] = v if np.isfinite(v) else None
    return out


def latency_stats(latencies_s: list[float]) -> dict | None:
    if not latencies_s:
        return None
    ms = np.asarray(latencies_s) * 1e3
    return {"p50_ms": round(float(np.percentile(ms, 50)), 3), "p99_ms": round(float(np.percentile(ms, 99)), 3),
            "max_ms": round(float(ms.max()), 3), "n": int(ms.size)}


def describe_error(where: str, err: BaseException) -> dict:
    if isinstance(err, InvalidAction):
        reason = f"invalid action: {err}"
    elif getattr(err, "is_object_error", False):  # a model that cannot serve the task: say why
        reason = f"unusable object: {err}"
    elif isinstance(err, SimulatorUnstable):
        reason = f"simulator unstable: {err}"
    elif where in SIMULATOR_PHASES:
        reason = f"simulator error ({where}): {type(err).__name__}"
    else:
        reason = f"policy error ({where}): {type(err).__name__}"
    return {"where": where, "type": type(err).__name__, "message": str(err), "reason": reason,
            "traceback": "".join(traceback.format_exception(type(err), err, err.__traceback__))}


def base_record(task: dict, policy_spec: str, config: str | None) -> dict:
    return {"env": task["env"], "split": task["split"], "level": task["level"], "policy": policy_spec,
            "config": config, **{k: task[k] for k in TASK_OBJECT_KEYS if k in task},
            "placeholder": False, "model_id": None, "target_index": None, "success": False,
            "flags": {}, "steps": 0, "terminated": False, "truncated": False, "wall_time_s": None,
            "started_at": None, "finished_at": None,
            "act_latency": None, "behavior_state": None, "failure_reason": None, "error": None, "video": None}


def run_episode(env, policy, task: dict, record: dict, video=None) -> dict:
    """Fill ``record`` by playing one episode. ``policy`` is a :class:`LoadedPolicy`."""
    level = int(task["level"])
    record["placeholder"] = policy.is_placeholder
    record["privileged"] = policy.privileged
    action_shape = env.action_space.shape
    max_steps = getattr(env.spec, "max_episode_steps", None) or DEFAULT_MAX_STEPS
    latencies: list[float] = []
    info: dict = {}
    record["started_at"] = round(time.time(), 3)
    start = time.perf_counter()
    phase = "env_reset"
    played = False  # the policy saw this episode (a failed reset leaves it on the last one's state)
    record["model_id"] = task.get("model")  # a folder's model, known even if its reset fails
    try:
        obs, info = env.reset(seed=level, options={"model_id": task["model"]} if task.get("model") else None)
        record["model_id"] = json_safe(info.get("model_id"))
        record["target_index"] = json_safe(info.get("target_index"))
        _film(video, env, task, 0, policy)
        phase = "policy_reset"
        policy.bind_env(env)
        policy.reset(obs)
        played = True
        for _ in range(max_steps):
            phase = "act"
            t = time.perf_counter()
            action = policy.act(obs)
            latencies.append(time.perf_counter() - t)
            phase = "check_action"
            action = check_action(action, action_shape)
            phase = "env_step"
            obs, _reward, terminated, truncated, info = env.step(action)
            record["steps"] += 1
            if info.get("sim_unstable"):  # the env ended it; the worker rebuilds the simulator
                record["terminated"] = True
                raise SimulatorUnstable(str(info.get("sim_unstable_reason", "non-finite physics state")))
            _film(video, env, task, record["steps"], policy)
            if terminated or truncated:
                record["terminated"], record["truncated"] = bool(terminated), bool(truncated)
                break
    except Exception as err:  # noqa: BLE001 - any failure ends this episode only
        record["error"] = describe_error(phase, err)
    record["wall_time_s"] = round(time.perf_counter() - start, 3)
    record["finished_at"] = round(time.time(), 3)
    record["flags"] = flags_of(info)
    record["success"] = bool(record["flags"].get("success", False)) and record["error"] is None
    record["act_latency"] = latency_stats(latencies)
    if played:
        record["behavior_state"] = _safe(policy.behavior_state)
        record["failure_reason"] = _safe(policy.failure_reason)
    return record


def _safe(getter):
    try:
        return getter()
    except Exception as err:  # noqa: BLE001 - a broken property must not lose the record
        return f"<{type(err).__name__} reading it>"


def _film(video, env, task, step, policy) -> None:
    if video is None:
        return
    state = _safe(policy.behavior_state)
    lines = [f"{short_name(task['env'])} {task['split']} level {task['level']}  step {step}"]
    if state is not None:
        lines.append(f"state: {state}")
    video.add(frame_from_env(env), lines)
