"""Typed parameters from ``configs/*.yaml``.

Every threshold and gain has a name in a YAML file and a field in a dataclass; this module
turns one into the other, refusing unknown keys so a typo in a config cannot pass silently.
"""
from __future__ import annotations

import dataclasses
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"
T = TypeVar("T")


def config_path(name: str | Path) -> Path:
    """``name`` as given if it is an existing path, else ``configs/<name>`` (``.yaml`` optional)."""
    p = Path(name)
    if p.exists():
        return p
    p = CONFIG_DIR / p
    return p if p.suffix else p.with_suffix(".yaml")


def load_yaml(name: str | Path) -> dict:
    path = config_path(name)
    with open(path) as f:
        data = yaml.safe_load(f) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


def from_dict(cls: type[T], data: dict[str, Any], where: str = "") -> T:
    """Build dataclass ``cls`` from ``data``; nested dataclass fields are built recursively."""
    if not isinstance(data, dict):
        raise ValueError(f"{where or cls.__name__}: expected a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(data) - names
    if unknown:
        raise ValueError(f"{where or cls.__name__}: unknown keys {sorted(unknown)} (known: {sorted(names)})")
    required = {f.name for f in dataclasses.fields(cls)
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING}
    missing = required - set(data)
    if missing:
        raise ValueError(f"{where or cls.__name__}: missing keys {sorted(missing)}")
    kwargs = {}
    for key, value in data.items():
        sub = _dataclass_in(hints[key])
        kwargs[key] = from_dict(sub, value, f"{where}.{key}" if where else key) if sub and isinstance(value, dict) \
            else value
    return cls(**kwargs)


def load_config(cls: type[T], name: str | Path, section: str | None = None) -> T:
    """Load ``configs/<name>.yaml`` (or one top-level ``section`` of it) into ``cls``."""
    data = load_yaml(name)
    if section is not None:
        data = data[section]
    return from_dict(cls, data, where=str(config_path(name)) + (f":{section}" if section else ""))


def _dataclass_in(hint) -> type | None:
    """The dataclass inside a type hint such as ``Foo`` or ``Foo | None``."""
    if dataclasses.is_dataclass(hint):
        return hint
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        for arg in typing.get_args(hint):
            if dataclasses.is_dataclass(arg):
                return arg
    return None


POLICY_VARIANTS = ("default", "paper")  # every task policy comes as these configs/<Task>_<variant>.yaml


def load_policy_variant(cls: type[T], task: str, variant: str, what: str) -> T:
    """``configs/<task>_<variant>.yaml`` into ``cls``; a clear error naming ``what`` (the
    policy) for a variant that does not exist."""
    if variant not in POLICY_VARIANTS:
        raise ValueError(f"{what} policy variant must be one of {POLICY_VARIANTS}, got {variant!r}")
    return load_config(cls, f"{task}_{variant}")
