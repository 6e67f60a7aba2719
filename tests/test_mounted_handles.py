"""The generator's bars on a mount plate, seen as a policy sees them: the candidates lie on the bar,
not on the plate running past it (simulator-free: the parts' surfaces sampled, back faces culled)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh

from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.perception import estimate_handle, grasp_candidates
from az_manipulator.sim.objects import splits
from az_manipulator.sim.objects.export import part_mesh

VIEWPOINT = np.array([-1.6, 0.0, 1.2])  # in front of the closed front (link frame: the front faces -x)
HANDLE_POINTS_PER_M2 = 4e6  # about a 0.5 mm spacing: plenty of points on a 1 cm bar
FRONT_POINTS_PER_M2 = 2e4  # the face round it: what the handle's face plane is read from
MOUNTED = [(e, name) for kind in ("drawer", "door") for split in ("train", "test")
           for e in splits.cabinet_models(kind, split) for name in splits.generate(e).meta["mounted_handles"]]


def seen_surface(parts, rng: np.random.Generator, per_m2: float) -> np.ndarray:
    """Surface points of ``parts`` (link frame) whose outward normal faces the viewpoint."""
    mesh = trimesh.util.concatenate([part_mesh(p) for p in parts])
    n = int(mesh.area * per_m2)
    pts, faces = trimesh.sample.sample_surface(mesh, n, seed=int(rng.integers(1 << 31)))
    normals = mesh.face_normals[faces]
    return pts[np.sum(normals * (VIEWPOINT - pts), axis=1) > 0]


def bar_extent(parts, along: int) -> tuple[float, float]:
    bar = part_mesh(next(p for p in parts if p.name == "handle_bar"))
    return float(bar.bounds[0][along]), float(bar.bounds[1][along])


@pytest.mark.parametrize("entry,name", MOUNTED, ids=[f"{e.model_id}-{n}" for e, n in MOUNTED])
def test_grasps_on_a_mounted_bar_lie_on_the_bar(entry, name):
    spec = splits.generate(entry)
    link = spec.link(name)
    handle = [p for p in link.parts if "handle" in p.name]
    front = next(p for p in link.parts if p.name in ("drawer_front", "door_panel"))
    rng = np.random.default_rng(0)
    handle_pts = seen_surface(handle, rng, HANDLE_POINTS_PER_M2)
    front_pts = seen_surface([front], rng, FRONT_POINTS_PER_M2)
    front_pts = front_pts[np.abs(front_pts[:, 0] - part_mesh(front).bounds[0][0]) < 1e-6]  # its face only
    cfg = CabinetPolicyConfig.load("OpenCabinetDoor" if entry.kind == "door" else "OpenCabinetDrawer", "default")
    est = estimate_handle(handle_pts, front_pts, 1, cfg.handle)
    along = 2 if spec.meta["handle_styles"][name] == "vertical_bar" else 1
    lo, hi = bar_extent(link.parts, along)
    plate = part_mesh(next(p for p in link.parts if p.name == "handle_mount")).bounds
    assert plate[1][along] - plate[0][along] > hi - lo  # the mask runs past the bar
    grasps = grasp_candidates(est, handle_pts, cfg.grasp, cfg.handle.round_ratio)
    assert grasps
    assert all(lo <= g.position[along] <= hi for g in grasps), [round(g.position[along], 3) for g in grasps]
    if min(lo - plate[0][along], plate[1][along] - hi) > cfg.grasp.along_step_m:  # past both ends
        return
    # The plate runs on past one end: the seed's placement (the whole mask) starts off the bar's middle.
    seed = grasp_candidates(est, handle_pts, dataclasses.replace(cfg.grasp, grip_standoff_m=None),
                            cfg.handle.round_ratio)
    assert abs(seed[0].position[along] - (lo + hi) / 2) > abs(grasps[0].position[along] - (lo + hi) / 2)
