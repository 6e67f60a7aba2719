"""Challenge observations from the simulator: merged point cloud of the three base cameras
with masks from SAPIEN's segmentation picture, and the agent vector."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sapien
from .single import only


@dataclass
class SegmentationIds:
    """Ids that make each mask. ``shape_ids`` match channel 0 of SAPIEN's Segmentation picture
    (render shapes: a handle is a visual part of its link), ``entity_ids`` channel 1 (links)."""

    shape_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint32))
    entity_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint32))

    def mask(self, seg: np.ndarray) -> np.ndarray:
        m = np.zeros(seg.shape[0], dtype=bool)
        if len(self.shape_ids):
            m |= np.isin(seg[:, 0], self.shape_ids)
        if len(self.entity_ids):
            m |= np.isin(seg[:, 1], self.entity_ids)
        return m


def link_entity_ids(links) -> np.ndarray:
    """Segmentation entity ids (channel 1) of ManiSkill Link objects (CPU sim: one object each)."""
    return np.array([only(lk).entity.per_scene_id for lk in links], dtype=np.uint32)


def render_shape_ids(link, name_contains: str) -> np.ndarray:
    """Channel-0 ids of a link's visual shapes whose name contains ``name_contains``."""
    ids = []
    entity = only(link).entity
    for comp in entity.components:
        if isinstance(comp, sapien.render.RenderBodyComponent):
            for shape in comp.render_shapes:
                if name_contains in shape.name:
                    ids.append(shape.per_scene_id)
    return np.array(ids, dtype=np.uint32)


def capture_pointcloud(render_cameras, masks: list[SegmentationIds]) -> dict:
    """Take pictures with SAPIEN camera components and merge them into the challenge format.

    Every pixel becomes a point (N = cameras x width x height), as in the original challenge.
    """
    xyz_all, rgb_all, seg_all = [], [], []
    for cam in render_cameras:
        cam.take_picture()
    for cam in render_cameras:
        pos = cam.get_picture("Position")  # (H, W, 4) camera-space OpenGL coordinates
        color = cam.get_picture("Color")  # (H, W, 4) float in [0, 1]
        seg = cam.get_picture("Segmentation")  # (H, W, 4) uint32: [shape id, entity id, ...]
        model = cam.get_model_matrix()  # camera (OpenGL) -> world
        p = pos[..., :3].reshape(-1, 3)
        xyz_all.append(p @ model[:3, :3].T + model[:3, 3])
        rgb_all.append(color[..., :3].reshape(-1, 3))
        seg_all.append(seg[..., :2].reshape(-1, 2))
    seg = np.concatenate(seg_all)
    masks_arr = np.stack([m.mask(seg) for m in masks], axis=1) if masks else np.zeros((len(seg), 0), bool)
    return {"xyz": np.concatenate(xyz_all).astype(np.float32),
            "rgb": np.clip(np.concatenate(rgb_all), 0, 1).astype(np.float32),
            "seg": masks_arr}
