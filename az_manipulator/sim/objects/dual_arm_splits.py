"""Model registry of the dual-arm tasks: the chairs of PushChair and the buckets of MoveBucket.

Counts follow the original challenge (docs/tasks.md): 26 training and 10 test chairs, 29 training
and 10 test buckets. The training counts are read from ManiSkill's shipped
``assets/partnet_mobility/meta/info_{chair,bucket}_train.json`` (one entry per original model);
buckets copy each entry's ``scale`` (0.3, one model 0.35), chairs use the contract scale 0.8
(their entries carry no scale). Test buckets take the scale of a training bucket drawn with a
fixed seed. Every (kind, split) has its own seed range, so no test object repeats a training
one. Bucket rims alternate with the seed's parity (see ``bucket.rim_style_of``), so each split
holds about half graspable and half too-thick rims.

Model ids read ``<kind>-<split>-<index:03d>``, e.g. ``chair-train-003``.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .bucket import generate_bucket
from .chair import CHAIR_SCALE, generate_chair
from .spec import ArticulationSpec

KINDS = ("chair", "bucket")
SPLITS = ("train", "test")
TEST_SIZE = 10  # docs/tasks.md: 10 unseen objects per task
SEED_BASE = {
    ("chair", "train"): 50_000,
    ("chair", "test"): 60_000,
    ("bucket", "train"): 70_000,
    ("bucket", "test"): 80_000,
}
_TEST_SCALE_SEED = 7_101  # draws the test buckets' scales from the training ones
_INFO_FILE = {"chair": "info_chair_train.json", "bucket": "info_bucket_train.json"}


@dataclass(frozen=True)
class DualModelEntry:
    model_id: str
    seed: int
    scale: float
    kind: str  # "chair" | "bucket"


def _check(value, allowed, what: str) -> None:
    if value not in allowed:
        raise ValueError(f"{what} must be one of {tuple(allowed)}, got {value!r}")


@lru_cache(maxsize=None)
def _train_info(kind: str) -> tuple[dict, ...]:
    """ManiSkill's shipped entries of the original training models, in file order."""
    from mani_skill import PACKAGE_ASSET_DIR

    path = PACKAGE_ASSET_DIR / "partnet_mobility" / "meta" / _INFO_FILE[kind]
    return tuple(json.loads(path.read_text()).values())


def _train_scales(kind: str) -> list[float]:
    if kind == "chair":
        return [CHAIR_SCALE] * len(_train_info(kind))
    return [float(e.get("scale", 0.3)) for e in _train_info(kind)]


def _test_scales(kind: str) -> list[float]:
    if kind == "chair":
        return [CHAIR_SCALE] * TEST_SIZE
    train = _train_scales(kind)
    picks = np.random.default_rng(_TEST_SCALE_SEED).integers(len(train), size=TEST_SIZE)
    return [train[i] for i in picks]


@lru_cache(maxsize=None)
def _split(kind: str, split: str) -> tuple[DualModelEntry, ...]:
    scales = _train_scales(kind) if split == "train" else _test_scales(kind)
    base = SEED_BASE[(kind, split)]
    return tuple(DualModelEntry(f"{kind}-{split}-{k:03d}", base + k, s, kind) for k, s in enumerate(scales))


def chair_models(split: str) -> list[DualModelEntry]:
    """The chairs of ``split`` ("train": 26, "test": 10)."""
    _check(split, SPLITS, "split")
    return list(_split("chair", split))


def bucket_models(split: str) -> list[DualModelEntry]:
    """The buckets of ``split`` ("train": 29, "test": 10)."""
    _check(split, SPLITS, "split")
    return list(_split("bucket", split))


def dual_models(kind: str, split: str) -> list[DualModelEntry]:
    _check(kind, KINDS, "kind")
    return chair_models(split) if kind == "chair" else bucket_models(split)


def get_dual_model(model_id: str) -> DualModelEntry:
    """The entry with id ``model_id``; ValueError naming the valid ids otherwise."""
    kind, _, rest = str(model_id).partition("-")
    split = rest.partition("-")[0]
    if kind in KINDS and split in SPLITS:
        for entry in dual_models(kind, split):
            if entry.model_id == model_id:
                return entry
    valid = [e.model_id for k in KINDS for s in SPLITS for e in dual_models(k, s)]
    raise ValueError(f"unknown model id {model_id!r}; valid ids: {valid}")


def generate_dual(entry: DualModelEntry) -> ArticulationSpec:
    """Build the spec of a registry entry."""
    _check(entry.kind, KINDS, "entry kind")
    if entry.kind == "chair":
        return generate_chair(entry.seed, entry.scale)
    return generate_bucket(entry.seed, entry.scale)
