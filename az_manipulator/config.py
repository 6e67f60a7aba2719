"""Typed parameters from the package's YAML configs (``az_manipulator/configs``).

Every threshold and gain has a name in a YAML file and a field in a dataclass; this module
turns one into the other, refusing unknown keys so a typo in a config cannot pass silently.

Configs ship inside the package (read through :mod:`importlib.resources`, so a wheel install
finds them). A task's policy has one full ``<Task>/default.yaml``; a variant file says
``base: default`` and holds only what differs: mappings are merged key by key over the base,
anything else replaces it.
"""
from __future__ import annotations

import dataclasses
import types
import typing
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")
BASE_KEY = "base"  # a variant's parent config, a name in the same folder (or the task's packaged folder)
MAX_BASE_DEPTH = 8  # a longer chain of bases is a cycle


def config_root() -> Traversable:
    """The packaged ``configs`` folder."""
    return resources.files("az_manipulator") / "configs"


def config_path(name: str | Path, folder: Traversable | None = None) -> Traversable | Path:
    """``name`` as given if it is an existing file, else ``<folder or configs>/<name>`` (``.yaml``
    optional)."""
    p = Path(name)
    if p.is_file():
        return p
    stem = str(name) if str(name).endswith((".yaml", ".yml")) else f"{name}.yaml"
    return (folder or config_root()).joinpath(stem)


def _read_mapping(path: Traversable | Path) -> dict:
    if not path.is_file():
        raise FileNotFoundError(f"no config file {path}")
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


def merge(base: dict, over: dict) -> dict:
    """``over`` on top of ``base``: nested mappings merged key by key, other values replaced."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


def load_yaml(name: str | Path, search: tuple[Traversable | Path, ...] = ()) -> dict:
    """A config file as a mapping, with its ``base`` chain merged in. ``base: NAME`` is looked
    up in the file's own folder, then in ``search``."""
    path = config_path(name, search[0] if search and not Path(name).is_file() else None)
    data, chain = _read_mapping(path), [str(path)]
    while BASE_KEY in data:
        base_name = data.pop(BASE_KEY)
        if len(chain) > MAX_BASE_DEPTH:
            raise ValueError(f"config bases nest too deep (a cycle?): {' -> '.join(chain)}")
        folders = [path.parent if isinstance(path, Path) else _parent(path), *search]
        candidates = [config_path(base_name, f) for f in folders]
        found = next((c for c in candidates if c.is_file()), None)
        if found is None:
            raise ValueError(f"{chain[-1]}: base {base_name!r} not found (tried {', '.join(map(str, candidates))})")
        path = found
        chain.append(str(found))
        data = merge(_read_mapping(found), data)
    return data


def _parent(path: Traversable) -> Traversable:
    """The folder holding a packaged file (Traversable has no ``.parent``)."""
    root = config_root()
    rel = Path(str(path)).relative_to(Path(str(root)))
    folder = root
    for part in rel.parts[:-1]:
        folder = folder / part
    return folder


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
        _check_literal(hints[key], value, f"{where}.{key}" if where else key)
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


def _check_literal(hint, value, where: str) -> None:
    """A ``Literal[...]`` field (or ``Literal[...] | None``) takes only the values it names."""
    options = [hint] if typing.get_origin(hint) is typing.Literal else \
        [a for a in typing.get_args(hint) if typing.get_origin(a) is typing.Literal]
    if not options or (value is None and type(None) in typing.get_args(hint)):
        return
    allowed = [v for lit in options for v in typing.get_args(lit)]
    if value not in allowed:
        raise ValueError(f"{where}: {value!r} is not one of {allowed}")


def _dataclass_in(hint) -> type | None:
    """The dataclass inside a type hint such as ``Foo`` or ``Foo | None``."""
    if dataclasses.is_dataclass(hint):
        return hint
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        for arg in typing.get_args(hint):
            if dataclasses.is_dataclass(arg):
                return arg
    return None


def task_config_dir(task: str) -> Traversable:
    """The packaged folder of one task's policy variants."""
    return config_root() / task


def policy_variants(task: str) -> tuple[str, ...]:
    """The packaged variants of ``task``'s policy (``default`` first)."""
    folder = task_config_dir(task)
    names = sorted(e.name[:-5] for e in folder.iterdir() if e.name.endswith(".yaml")) if folder.is_dir() else []
    return tuple(sorted(names, key=lambda n: (n != "default", n)))


def variant_path(task: str, variant: str | Path) -> Traversable | Path:
    """The file of policy variant ``variant`` of ``task``: a packaged name, or a YAML file's path.
    Raises ValueError naming the variants there are."""
    if Path(variant).is_file():
        return Path(variant)
    known = policy_variants(task)
    if str(variant) not in known:
        raise ValueError(f"{task} policy variant must be one of {known} or a YAML file's path, got {variant!r}")
    return task_config_dir(task) / f"{variant}.yaml"


def load_policy_variant(cls: type[T], task: str, variant: str | Path) -> T:
    """Policy variant ``variant`` of ``task`` (its ``base`` chain merged) into ``cls``."""
    path = variant_path(task, variant)
    data = load_yaml(path, search=(task_config_dir(task),))
    return from_dict(cls, data, where=str(path))
