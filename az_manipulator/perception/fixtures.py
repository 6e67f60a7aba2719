"""Recorded observations with the simulator's ground truth, as ``.npz`` files (``tests/data/``).

Sim-free on purpose: tests and offline policy checks replay these without SAPIEN. The
recorder (``az_manipulator/sim/recording.py``, the ``az-manipulator record`` command) writes them.

One file is one episode: a JSON ``meta`` (task, split, model id, level, joint type...) and
frames, each a challenge observation (``agent`` and a downsampled ``pointcloud`` keeping every
masked point) plus a dict of ground-truth arrays (world frame, metres and radians).

Storage, to keep fixtures small: ``xyz`` as int16 steps of :data:`XYZ_QUANTUM_M` about a
per-frame origin (within +-8 m of it; the recorder drops farther points), ``rgb`` as uint8,
masks bit-packed. :func:`load_fixture` gives back float32 ``xyz``/``rgb`` and bool ``seg``.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FORMAT_VERSION = 1
XYZ_QUANTUM_M = 0.00025  # 0.25 mm: far below the renderer's pixel footprint (~5 mm at 1 m)
XYZ_RANGE_M = XYZ_QUANTUM_M * 32767  # reach of the int16 encoding about the frame origin
DATA_DIR = Path(__file__).resolve().parents[2] / "tests" / "data"


@dataclass(frozen=True)
class Frame:
    """One step of an episode: what the policy saw and what was true."""

    kind: str  # "approach" | "open" | task-specific labels
    step: int  # env steps since reset
    obs: dict  # {"agent": (A,) float32, "pointcloud": {"xyz", "rgb", "seg"}}
    truth: dict  # name -> numpy array (world frame; units in the recorder's docstring)


@dataclass(frozen=True)
class Fixture:
    path: Path
    meta: dict
    frames: tuple[Frame, ...]

    @property
    def task(self) -> str:
        return self.meta["task"]

    @property
    def split(self) -> str:
        return self.meta["split"]

    def frames_of(self, kind: str) -> list[Frame]:
        return [f for f in self.frames if f.kind == kind]


def encode_xyz(xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(int16 codes, float64 origin). Points must lie within :data:`XYZ_RANGE_M` of the origin."""
    xyz = np.asarray(xyz, dtype=np.float64)
    origin = np.round((xyz.min(0) + xyz.max(0)) / 2, 3) if len(xyz) else np.zeros(3)
    codes = np.round((xyz - origin) / XYZ_QUANTUM_M)
    if len(codes) and np.abs(codes).max() > 32767:
        raise ValueError(f"points span more than +-{XYZ_RANGE_M:.2f} m about {origin}; crop them first")
    return codes.astype(np.int16), origin


def decode_xyz(codes: np.ndarray, origin: np.ndarray) -> np.ndarray:
    return (codes.astype(np.float64) * XYZ_QUANTUM_M + origin).astype(np.float32)


def save_fixture(path: str | Path, meta: dict, frames: list[Frame]) -> Path:
    """Write one episode. ``frames[i].obs['pointcloud']`` is stored as given (downsample first)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    frame_meta = []
    for i, fr in enumerate(frames):
        pc = fr.obs["pointcloud"]
        codes, origin = encode_xyz(pc["xyz"])
        seg = np.asarray(pc["seg"], dtype=bool)
        arrays[f"f{i}__xyz"] = codes
        arrays[f"f{i}__origin"] = origin
        arrays[f"f{i}__rgb"] = np.round(np.clip(pc["rgb"], 0, 1) * 255).astype(np.uint8)
        arrays[f"f{i}__seg"] = np.packbits(seg, axis=0)
        arrays[f"f{i}__agent"] = np.asarray(fr.obs["agent"], dtype=np.float32)
        for name, value in fr.truth.items():
            arrays[f"f{i}__truth__{name}"] = np.asarray(value)
        frame_meta.append({"kind": fr.kind, "step": int(fr.step), "n_points": int(len(seg)),
                           "n_masks": int(seg.shape[1])})
    full_meta = dict(meta, format_version=FORMAT_VERSION, frames=frame_meta)
    arrays["meta"] = np.frombuffer(json.dumps(full_meta, sort_keys=True).encode(), dtype=np.uint8)
    np.savez_compressed(path, **arrays)
    return path


def load_fixture(path: str | Path) -> Fixture:
    path = Path(path)
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(bytes(data["meta"]).decode())
        if meta.get("format_version") != FORMAT_VERSION:
            raise ValueError(f"{path}: fixture format {meta.get('format_version')}, this code reads {FORMAT_VERSION}")
        frames = []
        for i, fm in enumerate(meta["frames"]):
            n, k = fm["n_points"], fm["n_masks"]
            seg = np.unpackbits(data[f"f{i}__seg"], axis=0, count=n).astype(bool).reshape(n, k)
            pc = {"xyz": decode_xyz(data[f"f{i}__xyz"], data[f"f{i}__origin"]),
                  "rgb": data[f"f{i}__rgb"].astype(np.float32) / 255.0,
                  "seg": seg}
            prefix = f"f{i}__truth__"
            truth = {key[len(prefix):]: data[key] for key in data.files if key.startswith(prefix)}
            frames.append(Frame(fm["kind"], fm["step"], {"agent": data[f"f{i}__agent"], "pointcloud": pc}, truth))
    return Fixture(path, meta, tuple(frames))


def fixture_paths(task: str | None = None, split: str | None = None, directory: str | Path = DATA_DIR) -> list[Path]:
    """Fixture files named ``<task>__<split>__*.npz`` in ``directory``, sorted."""
    pattern = f"{task or '*'}__{split or '*'}__*.npz"
    return sorted(Path(directory).glob(pattern))


def fixture_name(task: str, split: str, model_id: str, link_index: int | None, level: int) -> str:
    target = f"__link{link_index}" if link_index is not None else ""
    return f"{task}__{split}__{model_id}{target}__level{level}.npz"
