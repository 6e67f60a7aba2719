"""Loading a policy class by ``module:Class`` and driving either interface the same way.

Two interfaces are accepted:
- the 2021 challenge's ``UserPolicy(env_name)``: ``obs_mode`` attribute, ``act(obs)``,
  optional ``reset()``;
- ManiSkill2's ``BasePolicy(env_id, observation_space, action_space)``: ``reset(obs)``,
  ``act(obs)`` and the class methods ``get_obs_mode(env_id)`` / ``get_control_mode(env_id)``.
A policy never receives the env: only the env name, and for ManiSkill2-style policies the
gymnasium spaces.
"""
from __future__ import annotations

import importlib
import inspect
import json

CHALLENGE = "challenge"
MANISKILL2 = "maniskill2"
OBS_MODES = ("pointcloud", "agent")
# Our tasks have one controller; these are its names in the challenge and in ManiSkill2.
CONTROL_MODES = (None, "challenge", "base_pd_joint_vel_arm_pd_joint_vel")


class PolicySpecError(ValueError):
    pass


def load_policy_class(spec: str):
    if spec.count(":") != 1 or not all(spec.split(":")):
        raise PolicySpecError(f"--policy must read module:Class, got {spec!r}")
    module_name, class_name = spec.split(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise PolicySpecError(f"cannot import policy module {module_name!r} ({err})") from None
    except Exception as err:  # a module that fails while importing is still a bad --policy
        raise PolicySpecError(f"importing policy module {module_name!r} failed: {type(err).__name__}: {err}") from None
    cls = getattr(module, class_name, None)
    if cls is None:
        raise PolicySpecError(f"policy module {module_name!r} has no {class_name!r}")
    if not callable(getattr(cls, "act", None)):
        raise PolicySpecError(f"policy {spec!r} has no act(obs) method")
    return cls


def interface_of(cls) -> str:
    return MANISKILL2 if callable(getattr(cls, "get_obs_mode", None)) else CHALLENGE


def accepts_config(cls) -> bool:
    try:
        params = inspect.signature(cls).parameters.values()
    except (TypeError, ValueError):
        return False
    return any(p.name == "config" or p.kind is inspect.Parameter.VAR_KEYWORD for p in params)


def json_safe(value):
    """Behavior states may be enums or objects: keep what JSON can hold, else their text."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    try:
        json.dumps(value)
        return value
    except (TypeError, ValueError):
        return str(value)


class PolicyFactory:
    """Builds one policy instance per env; the same code runs in the main process (checks)
    and in the workers (episodes)."""

    def __init__(self, spec: str, config: str | None = None):
        self.spec = spec
        self.config = config
        self.cls = load_policy_class(spec)
        self.interface = interface_of(self.cls)
        if config is not None and not accepts_config(self.cls):
            raise PolicySpecError(f"policy {spec!r} does not take a config= argument, so --config {config!r} "
                                  "cannot be passed to it")

    def declared_obs_mode(self, env_name: str) -> str | None:
        """The obs mode known without building the policy (None for a challenge-style policy
        that sets it in ``__init__``)."""
        if self.interface == MANISKILL2:
            return self.cls.get_obs_mode(env_name)
        mode = getattr(self.cls, "obs_mode", None)
        return mode if isinstance(mode, str) else None

    def check(self, env_name: str) -> None:
        mode = self.declared_obs_mode(env_name)
        if mode is not None and mode not in OBS_MODES:
            raise PolicySpecError(f"policy {self.spec!r} asks for obs mode {mode!r} on {env_name}; "
                                  f"the tasks offer {OBS_MODES}")
        if self.interface == MANISKILL2:
            get_control = getattr(self.cls, "get_control_mode", None)
            control = get_control(env_name) if callable(get_control) else None
            if control not in CONTROL_MODES:
                raise PolicySpecError(f"policy {self.spec!r} asks for control mode {control!r} on {env_name}; "
                                      f"the tasks have one controller, named {CONTROL_MODES[1:]}")

    def _kwargs(self) -> dict:
        return {"config": self.config} if self.config is not None else {}

    def build_challenge(self, env_name: str) -> "LoadedPolicy":
        policy = self.cls(env_name, **self._kwargs())
        mode = getattr(policy, "obs_mode", "pointcloud")
        if mode not in OBS_MODES:
            raise PolicySpecError(f"policy {self.spec!r} set obs_mode {mode!r}; the tasks offer {OBS_MODES}")
        return LoadedPolicy(policy, CHALLENGE, mode)

    def build_maniskill2(self, env_name: str, observation_space, action_space) -> "LoadedPolicy":
        policy = self.cls(env_name, observation_space, action_space, **self._kwargs())
        return LoadedPolicy(policy, MANISKILL2, self.cls.get_obs_mode(env_name))


class LoadedPolicy:
    """One interface over both policy styles."""

    def __init__(self, policy, interface: str, obs_mode: str):
        self.policy = policy
        self.interface = interface
        self.obs_mode = obs_mode

    @property
    def is_placeholder(self) -> bool:
        return bool(getattr(self.policy, "is_placeholder", False))

    @property
    def privileged(self) -> bool:
        """A simulation-side oracle that reads simulator state (never a perception result)."""
        return bool(getattr(self.policy, "requires_privileged_env", False))

    def bind_env(self, env) -> None:
        """Hand the simulator to a privileged oracle after each reset; other policies see only
        observations."""
        if self.privileged:
            self.policy.bind_env(env.unwrapped)

    def reset(self, obs) -> None:
        if self.interface == MANISKILL2:
            self.policy.reset(obs)
        elif callable(getattr(self.policy, "reset", None)):
            self.policy.reset()

    def act(self, obs):
        return self.policy.act(obs)

    def behavior_state(self):
        return json_safe(getattr(self.policy, "behavior_state", None))

    def failure_reason(self):
        return json_safe(getattr(self.policy, "failure_reason", None))
