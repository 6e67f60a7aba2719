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
class HandleConfig:
    ready_min_points: int
    ready_min_steps: int
    min_points: int
    voxel_m: float
    max_points: int
    extent_percentile: float
    knob_max_length_m: float
    bar_min_elongation: float
    vertical_min_cos: float
    front_fit_radius_m: float
    front_inlier_m: float
    front_iterations: int


@dataclass(frozen=True)
class GraspConfig:
    gripper_max_opening_m: float
    width_margin_m: float
    min_width_m: float
    friction_cone_deg: float
    axis_snap_deg: float
    normal_radius_m: float
    normal_max_nn: int
    mirror_completion: bool
    max_seed_points: int
    finger_depth_m: float
    min_clearance_m: float
    clearance_ref_m: float
    centroid_scale_m: float
    centroid_weight: float
    clearance_weight: float
    dedup_m: float
    max_grasps: int
    seed: int

    @property
    def max_width_m(self) -> float:
        return self.gripper_max_opening_m - self.width_margin_m


@dataclass(frozen=True)
class OpeningConfig:
    min_points: int
    slab_m: float
    slab_min_fraction: float
    ransac_iterations: int
    ransac_inlier_m: float
    plane_max_tilt_deg: float
    door_thickness_m: float
    min_angle_for_hinge_deg: float
    seed: int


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
    object_min_z_m: float
    cluster_cell_m: float


@dataclass(frozen=True)
class ChairConfig:
    min_points: int
    backrest_min_height_fraction: float
    backrest_min_points: int
    extent_percentile: float
    cluster_cell_m: float
    min_height_m: float
    footprint_depth_m: float
    min_seat_offset_m: float


@dataclass(frozen=True)
class PerceptionConfig:
    cloud: CloudConfig
    handle: HandleConfig
    grasp: GraspConfig
    opening: OpeningConfig
    rim: RimConfig
    chair: ChairConfig

    @classmethod
    def load(cls, name: str = "perception") -> "PerceptionConfig":
        return load_config(cls, name)


@lru_cache(maxsize=1)
def default_config() -> PerceptionConfig:
    """``configs/perception.yaml``, loaded once."""
    return PerceptionConfig.load()
