"""The mobile-panda URDFs that ship in mani-skill's wheel, made loadable.

The wheel's URDFs name ``.dae`` visual meshes where it ships ``.glb`` files of the same names.
We rewrite those names (and make every mesh path absolute) into a cache directory, never into
site-packages. With ``visual="light"`` the ``<visual>`` meshes are swapped for decimated copies
(:mod:`.light_meshes`); ``<collision>`` meshes are never touched.
"""
from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

from mani_skill import PACKAGE_ASSET_DIR

from ...cache import cache_root
from .light_meshes import LIGHT_FACES_PER_MESH, light_mesh

PANDA_DIR = Path(PACKAGE_ASSET_DIR) / "robots" / "panda"
URDF_NAMES = {"single": "mobile_panda_single_arm.urdf", "dual": "mobile_panda_dual_arm.urdf"}
ROBOT_VISUALS = ("light", "full")  # decimated visual meshes, or the shipped ones


def cache_dir() -> Path:
    return cache_root()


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


def lighten_visuals(text: str, mesh_dir: Path, target_faces: int = LIGHT_FACES_PER_MESH) -> str:
    """Swap every mesh inside a ``<visual>`` element for its decimated copy in ``mesh_dir``.

    ``text`` must already name absolute mesh paths (:func:`rewrite_urdf`).
    """

    def lighten(m: re.Match) -> str:
        return f'filename="{light_mesh(Path(m.group(1)), mesh_dir, target_faces)}"'

    def visual(block: re.Match) -> str:
        return re.sub(r'filename="([^"]+)"', lighten, block.group(0))

    return re.sub(r"<visual\b.*?</visual>", visual, text, flags=re.DOTALL)


def check_robot_visual(robot_visual: str) -> None:
    if robot_visual not in ROBOT_VISUALS:
        raise ValueError(f"robot_visual must be one of {ROBOT_VISUALS}, got {robot_visual!r}")


def robot_urdf(arms: str, visual: str = "full") -> Path:
    """Path of the loadable URDF for ``arms`` in {'single', 'dual'} with ``visual`` meshes in
    :data:`ROBOT_VISUALS` (written once, cached; light meshes are made on first use)."""
    if arms not in URDF_NAMES:
        raise ValueError(f"arms must be one of {sorted(URDF_NAMES)}, got {arms!r}")
    check_robot_visual(visual)
    src = PANDA_DIR / URDF_NAMES[arms]
    text = src.read_text()
    root = cache_dir() / "robots"
    text = rewrite_urdf(text, PANDA_DIR)
    if visual == "light":
        text = lighten_visuals(text, root / "light_meshes", LIGHT_FACES_PER_MESH)  # names carry hashes
    digest = hashlib.sha1((str(src) + text).encode()).hexdigest()[:10]
    out = root / f"{src.stem}.{visual}.{digest}.urdf"
    if not out.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(text)
        tmp.replace(out)
    return out
