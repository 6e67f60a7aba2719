"""Policy variants: ``--config NAME`` names a packaged variant ``az_manipulator/configs/<Task>/<NAME>.yaml``
(``default``, ``paper``) or the path of a YAML file of the user's (``base: default`` and what differs).

The evaluator only checks that the variant exists; the policy reads it (it gets ``config=NAME``).
"""
from __future__ import annotations

import re
from pathlib import Path

from ..config import policy_variants, variant_path
from .envs import short_name


class VariantError(ValueError):
    pass


def task_of_env(env_id: str) -> str:
    """``OpenCabinetDrawer-v0`` -> ``OpenCabinetDrawer``."""
    return re.sub(r"-v\d+$", "", short_name(env_id))


def find_variant(name: str, env_id: str):
    """The file of variant ``name`` for ``env_id``; :class:`VariantError` naming those there are."""
    task = task_of_env(env_id)
    if not Path(name).is_file() and not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise VariantError(f"--config {name!r} is neither a variant name (letters, digits, _ . - only) "
                           f"nor a YAML file")
    try:
        return variant_path(task, name)
    except ValueError:
        known = policy_variants(task)
        choices = f"choose from {', '.join(known)}" if known else f"{task} has no packaged variants"
        raise VariantError(f"unknown --config {name!r} for {task}: {choices}, or give a YAML file's path") from None
