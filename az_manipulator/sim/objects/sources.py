"""Where a task's objects come from: ``objects=`` of the envs and ``--objects`` of the CLI.

- ``"procedural"`` (default): our generated train / test splits;
- ``"maniskill"``: the original challenge's training objects, from ManiSkill3's asset folder
  (``$MS_ASSET_DIR/data``, default ``~/.maniskill/data``) as its ``download_asset`` lays them
  out, with the per-model metadata of the wheel's ``assets/partnet_mobility/meta``;
- a folder of PartNet-Mobility model folders (``<DIR>/<id>/mobility[_cvx].urdf``).

Real models take the original challenge's mean scale of their task (from the same metadata)
unless a scale is given.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from .chair import CHAIR_SCALE  # the chair metadata has no scale; the original used 0.8 for all
from .partnet import find_urdf, is_model_folder

PROCEDURAL, MANISKILL = "procedural", "maniskill"
# Task -> ManiSkill3's metadata category and its download group
TASK_CATEGORY = {"OpenCabinetDrawer": "cabinet_drawer", "OpenCabinetDoor": "cabinet_door",
                 "PushChair": "chair", "MoveBucket": "bucket"}
DOWNLOAD_GROUP = {"cabinet_drawer": "partnet_mobility_cabinet", "cabinet_door": "partnet_mobility_cabinet",
                  "chair": "partnet_mobility_chair", "bucket": "partnet_mobility_bucket"}


class ObjectSourceError(ValueError):
    pass


@dataclass(frozen=True)
class RealModel:
    """One real model: its id, URDF, scale and what the metadata says of it."""

    model_id: str
    urdf: Path
    scale: float
    num_target_links: int | None = None
    meta: dict = field(default_factory=dict, compare=False, hash=False)  # chair: initial_qpos, position, rotation


def describe_objects(value) -> str:
    """A short label for tables: 'procedural', 'maniskill' or 'real:<folder name>'."""
    v = str(value)
    return v if v in (PROCEDURAL, MANISKILL) else f"real:{Path(v).name}"


def check_objects(value) -> str:
    """``value`` as given (``procedural`` / ``maniskill``) or as an absolute folder path."""
    if value is None or value == PROCEDURAL:
        return PROCEDURAL
    if value == MANISKILL:
        return MANISKILL
    folder = Path(value).expanduser()
    if not folder.is_dir():
        raise ObjectSourceError(f"objects must be 'procedural', 'maniskill' or a folder of PartNet-Mobility "
                                f"model folders; {str(value)!r} is neither")
    return str(folder.resolve())


def object_env_kwargs(objects: str | None, split: str, object_scale: float | None = None) -> dict:
    """The env kwargs that select a source: the split for procedural objects, else the source
    (and the scale when one is given; the split does not apply)."""
    if objects in (None, PROCEDURAL):
        return {"split": split}
    return {"objects": objects, **({"object_scale": object_scale} if object_scale is not None else {})}


def check_scale(scale) -> float | None:
    if scale is None:
        return None
    try:
        s = float(scale)
    except (TypeError, ValueError):
        s = float("nan")
    if not s > 0 or s != s or s == float("inf"):
        raise ObjectSourceError(f"object scale must be a positive number, got {scale!r}")
    return s


@lru_cache(maxsize=None)
def train_metadata(category: str) -> dict:
    """ManiSkill3's shipped ``info_<category>_train.json`` (model id -> its entry)."""
    from mani_skill import PACKAGE_ASSET_DIR

    path = Path(PACKAGE_ASSET_DIR) / "partnet_mobility" / "meta" / f"info_{category}_train.json"
    return json.loads(path.read_text())


def mean_train_scale(task: str) -> float:
    """The original challenge's mean object scale of ``task`` (about 0.53 cabinets, 0.3 buckets)."""
    category = TASK_CATEGORY[task]
    scales = [e["scale"] for e in train_metadata(category).values() if "scale" in e]
    return float(sum(scales) / len(scales)) if scales else CHAIR_SCALE


def folder_models(folder: str | os.PathLike, task: str, scale: float | None = None) -> list[RealModel]:
    """Every model folder in ``folder`` (sorted by name), or ``folder`` itself if it is one."""
    root = Path(folder)
    dirs = [root] if is_model_folder(root) else [root / m for m in folder_model_ids(root)]
    if not dirs:
        raise ObjectSourceError(f"no PartNet-Mobility model in {root}: expected sub-folders holding "
                                "mobility.urdf or mobility_cvx.urdf")
    s = mean_train_scale(task) if scale is None else scale
    return [RealModel(d.name, find_urdf(d), s) for d in dirs]


def folder_model_ids(folder: str | os.PathLike) -> list[str]:
    """The ids (folder names) of the models in ``folder``, sorted; a model folder is its own."""
    root = Path(folder)
    if is_model_folder(root):
        return [root.name]
    return sorted(d.name for d in root.iterdir() if d.is_dir() and is_model_folder(d))


def maniskill_asset_dir() -> Path:
    """``$MS_ASSET_DIR/data`` (default ``~/.maniskill/data``), read at call time as ManiSkill3 does."""
    base = os.environ.get("MS_ASSET_DIR") or os.path.join(os.path.expanduser("~"), ".maniskill")
    return Path(base) / "data"


def maniskill_models(task: str, scale: float | None = None) -> list[RealModel]:
    """The original training objects of ``task`` from ManiSkill3's download, metadata order."""
    category = TASK_CATEGORY[task]
    meta = train_metadata(category)
    dataset = maniskill_asset_dir() / "partnet_mobility" / "dataset"
    models, missing = [], []
    for model_id, entry in meta.items():
        folder = dataset / str(model_id)
        if not is_model_folder(folder):
            missing.append(str(model_id))
            continue
        s = scale if scale is not None else float(entry.get("scale", CHAIR_SCALE))
        extra = {k: entry[k] for k in ("initial_qpos", "position", "rotation") if k in entry}
        models.append(RealModel(str(model_id), find_urdf(folder), s, entry.get("num_target_links"), extra))
    if missing:
        group = DOWNLOAD_GROUP[category]
        raise ObjectSourceError(
            f"{len(missing)} of the {len(meta)} original {category} models are not in {dataset} "
            f"(missing e.g. {', '.join(missing[:3])}). Download them with:\n"
            f"    python -m mani_skill.utils.download_asset {group}\n"
            "(set MS_ASSET_DIR first to keep them somewhere other than ~/.maniskill)")
    return models


def check_object_source(value, env_ids, scale=None) -> str:
    """``value`` checked for the CLI before any simulator starts: a folder must hold models, the
    ManiSkill3 download must be there for each task; returns what :func:`check_objects` does."""
    objects = check_objects(value)
    if objects == PROCEDURAL:
        if scale is not None:
            raise ObjectSourceError("--object-scale applies to real objects (--objects maniskill or a folder)")
        return objects
    for env_id in env_ids:
        task = env_id.split(":", 1)[-1].rsplit("-", 1)[0]
        if task not in TASK_CATEGORY:
            raise ObjectSourceError(f"--objects {value!r} serves the challenge tasks only, not {env_id!r}")
        real_models(objects, task, check_scale(scale))
    return objects


def real_models(objects: str, task: str, scale: float | None = None) -> list[RealModel]:
    """The models of a non-procedural source (``objects`` as :func:`check_objects` returns it)."""
    if objects == MANISKILL:
        return maniskill_models(task, scale)
    return folder_models(objects, task, scale)
