"""The mobile-panda URDFs that ship in mani-skill's wheel, made loadable.

The wheel's URDFs name ``.dae`` visual meshes where it ships ``.glb`` files of the same names.
We rewrite those names (and make every mesh path absolute) into a cache directory, never into
site-packages.
"""
from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

from mani_skill import PACKAGE_ASSET_DIR

PANDA_DIR = Path(PACKAGE_ASSET_DIR) / "robots" / "panda"
URDF_NAMES = {"single": "mobile_panda_single_arm.urdf", "dual": "mobile_panda_dual_arm.urdf"}


def cache_dir() -> Path:
    root = os.environ.get("AZ_MANIPULATOR_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "az_manipulator")
    return Path(root)


def rewrite_urdf(text: str, asset_dir: Path) -> str:
    """Point every mesh at an existing absolute file, swapping ``.dae`` for the shipped ``.glb``."""

    def fix(m: re.Match) -> str:
        rel = m.group(1)
        path = asset_dir / rel
        if path.suffix == ".dae" and not path.exists() and path.with_suffix(".glb").exists():
            path = path.with_suffix(".glb")
        if not path.exists():
            raise FileNotFoundError(f"robot mesh {rel!r} not found under {asset_dir}")
        return f'filename="{path}"'

    return re.sub(r'filename="([^"]+)"', fix, text)


def robot_urdf(arms: str) -> Path:
    """Path of the loadable URDF for ``arms`` in {'single', 'dual'} (written once, cached)."""
    if arms not in URDF_NAMES:
        raise ValueError(f"arms must be one of {sorted(URDF_NAMES)}, got {arms!r}")
    src = PANDA_DIR / URDF_NAMES[arms]
    text = src.read_text()
    digest = hashlib.sha1((str(src) + text).encode()).hexdigest()[:10]
    out = cache_dir() / "robots" / f"{src.stem}.{digest}.urdf"
    if not out.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(rewrite_urdf(text, PANDA_DIR))
        tmp.replace(out)
    return out
