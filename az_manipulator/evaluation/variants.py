"""Policy variants: ``--config NAME`` names ``configs/<task>_<NAME>.yaml`` or ``configs/<NAME>.yaml``.

The evaluator only checks that the variant exists; the policy reads it (it gets ``config=NAME``).
"""
from __future__ import annotations

import re
from pathlib import Path

from .envs import short_name


class VariantError(ValueError):
    pass


def config_dirs() -> list[Path]:
    """The working directory's ``configs/`` first, then the repository's."""
    repo = Path(__file__).resolve().parents[2] / "configs"
    cwd = Path.cwd() / "configs"
    return [cwd] if cwd.resolve() == repo else [cwd, repo]


def task_stems(env_id: str) -> list[str]:
    """``OpenCabinetDrawer-v0`` -> ``OpenCabinetDrawer``, ``open_cabinet_drawer``."""
    task = re.sub(r"-v\d+$", "", short_name(env_id))
    snake = re.sub(r"(?<!^)(?=[A-Z])", "_", task).lower()
    return [task, snake]


def find_variant(name: str, env_id: str) -> Path:
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise VariantError(f"--config {name!r} is not a variant name (letters, digits, _ . - only)")
    tried = []
    for folder in config_dirs():
        for stem in task_stems(env_id):
            tried.append(folder / f"{stem}_{name}.yaml")
        tried.append(folder / f"{name}.yaml")
    for path in tried:
        if path.is_file():
            return path
    shown = ", ".join(str(p) for p in tried[: len(task_stems(env_id)) + 1])
    raise VariantError(f"unknown --config {name!r} for {short_name(env_id)}: none of {shown} exists")
