"""Typed perception parameters; ``configs/perception.yaml`` is their one source."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from az_manipulator.config import load_config


@dataclass(frozen=True)
class CloudConfig:
    ground_z_m: float
    max_abs_coord_m: float


@dataclass(frozen=True)
class RimConfig:
    min_points: int
    slice_m: float
    slice_min_points: int
    slice_min_fraction_of_peak: float
    top_band_m: float
    thickness_percentiles: list
    thin_rim_max_m: float
    min_radius_m: float
    max_radius_m: float


@dataclass(frozen=True)
class ChairConfig:
    min_points: int
    backrest_min_height_fraction: float
    backrest_min_points: int
    extent_percentile: float
    footprint_depth_m: float
    min_seat_offset_m: float


@dataclass(frozen=True)
class PerceptionConfig:
    cloud: CloudConfig
    rim: RimConfig
    chair: ChairConfig

    @classmethod
    def load(cls, name: str = "perception") -> "PerceptionConfig":
        return load_config(cls, name)


@lru_cache(maxsize=1)
def default_config() -> PerceptionConfig:
    """``configs/perception.yaml``, loaded once."""
    return PerceptionConfig.load()
