"""Model registry: which procedural objects make up each task's train and test split.

The original challenge used PartNet-Mobility models; ManiSkill3 still ships their per-model
``scale`` and ``num_target_links`` in ``assets/partnet_mobility/meta/info_*_train.json``.
Training model k copies those two numbers from the k-th entry (file order) and gets a fixed
seed for the generator; the unseen test models use other seeds and draw their numbers from the
training entries. Model ids read ``<kind>-<split>-<index:03d>``, e.g. ``drawer-train-003``.

Other object families (chairs, buckets) plug in through :data:`FAMILIES` and :data:`GENERATORS`.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

from .cabinet import generate_cabinet
from .spec import ArticulationSpec

SPLITS = ("train", "test")
TEST_SIZE = 10
# Disjoint seed ranges per (kind, split), so no test cabinet repeats a training one.
SEED_BASE = {
    ("drawer", "train"): 10_000,
    ("drawer", "test"): 20_000,
    ("door", "train"): 30_000,
    ("door", "test"): 40_000,
}
# Fixed rng seeds for drawing the test models' scale / target-link counts.
_TEST_DRAW_SEED = {"drawer": 7_001, "door": 7_002}
# Test scales are a train scale times U(1 - j, 1 + j), kept inside the train range.
_TEST_SCALE_JITTER = 0.05


@dataclass(frozen=True)
class ModelEntry:
    model_id: str
    seed: int
    scale: float
    num_target_links: int
    kind: str


def _check(value: str, allowed, what: str) -> None:
    if value not in allowed:
        raise ValueError(f"{what} must be one of {tuple(allowed)}, got {value!r}")


def _model_id(kind: str, split: str, index: int) -> str:
    return f"{kind}-{split}-{index:03d}"


@lru_cache(maxsize=None)
def _partnet_train_info(kind: str) -> tuple[tuple[float, int], ...]:
    """(scale, num_target_links) of ManiSkill's shipped cabinet training entries, file order."""
    from mani_skill import PACKAGE_ASSET_DIR

    path = PACKAGE_ASSET_DIR / "partnet_mobility" / "meta" / f"info_cabinet_{kind}_train.json"
    entries = json.loads(path.read_text())  # dicts keep the file's order
    return tuple((float(e["scale"]), int(e["num_target_links"])) for e in entries.values())


def _cabinet_train(kind: str) -> tuple[ModelEntry, ...]:
    base = SEED_BASE[(kind, "train")]
    return tuple(ModelEntry(_model_id(kind, "train", k), base + k, scale, n, kind)
                 for k, (scale, n) in enumerate(_partnet_train_info(kind)))


def _cabinet_test(kind: str) -> tuple[ModelEntry, ...]:
    """Unseen models: each copies a random training entry's (scale, count) pair, keeping the
    dataset's link between size and number of doors/drawers, and jitters the scale a little."""
    info = _partnet_train_info(kind)
    scales = [s for s, _ in info]
    rng = np.random.default_rng(_TEST_DRAW_SEED[kind])
    picks = rng.integers(len(info), size=TEST_SIZE)
    jitter = rng.uniform(1 - _TEST_SCALE_JITTER, 1 + _TEST_SCALE_JITTER, size=TEST_SIZE)
    base = SEED_BASE[(kind, "test")]
    entries = []
    for k, (pick, j) in enumerate(zip(picks, jitter)):
        scale, n = info[pick]
        scale = float(np.clip(scale * j, min(scales), max(scales)))
        entries.append(ModelEntry(_model_id(kind, "test", k), base + k, scale, n, kind))
    return tuple(entries)


@lru_cache(maxsize=None)
def _cabinet_split(kind: str, split: str) -> tuple[ModelEntry, ...]:
    return _cabinet_train(kind) if split == "train" else _cabinet_test(kind)


def cabinet_models(kind: str, split: str) -> list[ModelEntry]:
    """Cabinets of ``kind`` ("drawer" or "door") in ``split`` ("train" or "test")."""
    _check(kind, ("drawer", "door"), "kind")
    _check(split, SPLITS, "split")
    return list(_cabinet_split(kind, split))


# Model id prefix (the entry's kind) -> split -> entries. Chairs and buckets add theirs here.
FAMILIES: dict[str, Callable[[str], list[ModelEntry]]] = {
    "drawer": lambda split: cabinet_models("drawer", split),
    "door": lambda split: cabinet_models("door", split),
}

# Entry kind -> generator of its spec.
GENERATORS: dict[str, Callable[[ModelEntry], ArticulationSpec]] = {
    "drawer": lambda e: generate_cabinet(e.seed, "drawer", e.scale, e.num_target_links),
    "door": lambda e: generate_cabinet(e.seed, "door", e.scale, e.num_target_links),
}


def models(kind: str, split: str) -> list[ModelEntry]:
    """Entries of any registered family."""
    _check(kind, FAMILIES, "kind")
    _check(split, SPLITS, "split")
    return FAMILIES[kind](split)


def get_model(model_id: str) -> ModelEntry:
    """The entry with id ``model_id`` (``<kind>-<split>-<index:03d>``)."""
    kind, _, rest = model_id.partition("-")
    split, _, _index = rest.partition("-")
    if kind in FAMILIES and split in SPLITS:
        for entry in FAMILIES[kind](split):
            if entry.model_id == model_id:
                return entry
    raise ValueError(f"unknown model id {model_id!r}; ids look like '<kind>-<split>-<index:03d>' with "
                     f"kind in {tuple(FAMILIES)} and split in {SPLITS}, e.g. 'drawer-train-003', 'door-test-007'")


def generate(entry: ModelEntry) -> ArticulationSpec:
    """Build the spec of a registry entry."""
    _check(entry.kind, GENERATORS, "entry kind")
    return GENERATORS[entry.kind](entry)
