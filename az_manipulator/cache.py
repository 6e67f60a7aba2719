"""Where the package keeps what it makes once and reuses (both sides use it, simulator-free):
``$AZ_MANIPULATOR_CACHE``, else ``$XDG_CACHE_HOME/az_manipulator`` (``~/.cache/az_manipulator``).
Sub-folders: ``drake`` (planning URDFs), ``robots`` (light meshes), ``coacd`` (collision
decompositions of real models), ``untextured`` (model meshes whose textures are missing)."""
from __future__ import annotations

import os
from pathlib import Path


def cache_root() -> Path:
    root = os.environ.get("AZ_MANIPULATOR_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "az_manipulator")
    return Path(root)
