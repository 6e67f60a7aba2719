"""Convex decomposition of raw PartNet-Mobility collision meshes with CoACD, cached on disk.

SAPIEN turns a mesh file into one convex hull per connected component, and a raw PartNet part
is one component: a bucket becomes a solid block, a drawer a closed box, a bar handle a slab
that fills the gap behind the bar. CoACD splits such a part into a few hulls that keep its
cavities. It is slow (seconds per part) and can crash on broken meshes, so each part runs in
its own process once and its hulls are stored under the cache folder, keyed by the hash of the
mesh file and of the CoACD parameters: a fresh machine decomposes on first use, never again.

Run as a module it is that worker process: ``python -m az_manipulator.sim.objects.decomposition
MESH OUT.obj PARAMS_JSON``.
"""
from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

from ...cache import cache_root

CACHE_VERSION = 2  # bump when the stored format changes


@dataclass(frozen=True)
class CoacdParams:
    """CoACD settings, chosen for speed on 2 cores: a real bucket's body in about 10 s of CPU
    (CoACD's defaults take about 40 s) with walls a few cm thick, so the 5 cm ball settles on
    the bucket's floor and a finger fits beside the rim. CoACD cuts along axis planes only, so a
    round wall needs many hulls: 12 left chunks 11 cm thick inside a 34 cm bucket."""

    threshold: float = 0.05  # concavity tolerated per hull, relative to the part's size
    max_convex_hull: int = 24  # hulls per part at most (physics cost per contact)
    preprocess_mode: str = "auto"  # CoACD repairs non-manifold meshes first when it must
    preprocess_resolution: int = 20  # voxel resolution of that repair
    resolution: int = 500  # surface samples per concavity estimate
    mcts_nodes: int = 10
    mcts_iterations: int = 30
    mcts_max_depth: int = 2
    seed: int = 0


DEFAULT_PARAMS = CoacdParams()
# A part whose convex hull lies this close to its surface everywhere is stored as that one hull
# without running CoACD: planks and panels, most of a real model's parts, take milliseconds
# instead of seconds. The tolerance is the larger of a share of the part's largest extent and
# a distance in the world (half a Panda finger's width), so it depends on the model's scale.
HULL_FIT_RELATIVE = 0.03
HULL_FIT_WORLD_M = 0.01
HULL_FIT_SAMPLES = 3000  # points sampled on the hull (and 4x as many on the part)
PART_TIMEOUT_S = 300.0  # one part; past it the part keeps its single hull, with a warning


class DecompositionWarning(UserWarning):
    pass


def cache_path(mesh_file: str | os.PathLike, scale: float, params: CoacdParams = DEFAULT_PARAMS) -> Path:
    """Where the hulls of ``mesh_file`` live: keyed by its bytes, the parameters and the hull-fit
    tolerance in the mesh's own units (which the model's scale decides)."""
    h = hashlib.sha256(Path(mesh_file).read_bytes())
    key = {"params": asdict(params), "version": CACHE_VERSION, "fit_relative": HULL_FIT_RELATIVE,
           "fit_mesh_units": round(HULL_FIT_WORLD_M / scale, 4)}
    h.update(json.dumps(key, sort_keys=True).encode())
    return cache_root() / "coacd" / f"{h.hexdigest()[:24]}.obj"


def decompose_all(mesh_files, scale: float, params: CoacdParams = DEFAULT_PARAMS, workers: int | None = None,
                  progress=None) -> dict[str, Path | None]:
    """mesh file -> its cached hulls (``None`` where CoACD failed: the part keeps one hull), for
    a model loaded at ``scale``.

    Parts missing from the cache are decomposed, ``workers`` at a time (default: the CPU count,
    at most 4); ``progress(done, total, name)`` is told of each finished part."""
    files = list(dict.fromkeys(str(f) for f in mesh_files))
    out = {f: cache_path(f, scale, params) for f in files}
    todo = [f for f in files if not out[f].is_file()]
    todo = [f for f in todo if not _store_if_hull_fits(f, out[f], HULL_FIT_WORLD_M / scale)]
    if todo:
        n = max(1, min(workers or min(os.cpu_count() or 1, 4), len(todo)))
        done = 0

        def run(f):
            return f, _decompose_in_subprocess(f, out[f], params)

        with ThreadPoolExecutor(n) as pool:
            for f, ok in pool.map(run, todo):
                done += 1
                if not ok:
                    out[f] = None
                if progress is not None:
                    progress(done, len(todo), Path(f).name)
    return out


def _decompose_in_subprocess(mesh_file: str, target: Path, params: CoacdParams) -> bool:
    """One part in its own process (CoACD may crash on a broken mesh); True when stored."""
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(f".{os.getpid()}.{os.urandom(4).hex()}.tmp")
    env = {**os.environ, "OMP_NUM_THREADS": "1"}  # the pool is the parallelism
    attempts = [params] if params.preprocess_mode == "on" else [params, _with_preprocess_on(params)]
    error = ""
    for p in attempts:
        try:
            proc = subprocess.run([sys.executable, "-m", __name__, mesh_file, str(tmp), json.dumps(asdict(p))],
                                  capture_output=True, text=True, timeout=PART_TIMEOUT_S, env=env)
        except subprocess.TimeoutExpired:
            error = f"timed out after {PART_TIMEOUT_S:.0f} s"
            continue
        if proc.returncode == 0 and tmp.is_file():
            tmp.replace(target)  # atomic: two workers may decompose the same part at once
            return True
        error = f"exit code {proc.returncode}: {proc.stderr.strip()[-300:]}"
    tmp.unlink(missing_ok=True)
    warnings.warn(f"CoACD failed on {mesh_file} ({error}); this part keeps a single convex hull",
                  DecompositionWarning, stacklevel=3)
    return False


def _load_mesh(mesh_file: str):
    import trimesh

    mesh = trimesh.load(mesh_file, force="mesh", process=True)
    if len(mesh.faces) == 0:
        raise ValueError(f"{mesh_file} has no faces")
    return mesh


def hull_fits(mesh, min_tolerance: float, relative: float = HULL_FIT_RELATIVE,
              samples: int = HULL_FIT_SAMPLES) -> bool:
    """Whether ``mesh``'s convex hull stays within max(``relative`` x its largest extent,
    ``min_tolerance``) of its surface (then the hull is the part, up to that tolerance)."""
    import numpy as np
    from scipy.spatial import cKDTree

    if mesh.is_watertight and mesh.is_convex:
        return True
    hull = mesh.convex_hull
    size = float(np.max(hull.extents))
    if size <= 0:
        return True
    rng = np.random.default_rng(0)
    on_hull = hull.sample(samples, seed=rng)
    on_part = np.concatenate([mesh.sample(4 * samples, seed=rng), mesh.vertices])
    gap, _ = cKDTree(on_part).query(on_hull)
    return bool(np.max(gap) <= max(relative * size, min_tolerance))


def _store_if_hull_fits(mesh_file: str, target: Path, min_tolerance: float) -> bool:
    try:
        mesh = _load_mesh(mesh_file)
        if not hull_fits(mesh, min_tolerance):
            return False
    except Exception:  # noqa: BLE001 - a mesh trimesh cannot judge goes to CoACD (and its fallback)
        return False
    _write_hulls([mesh.convex_hull], target)
    return True


def hulls_obj_text(hulls) -> str:
    """Hulls as one OBJ file, one object each: SAPIEN makes one convex shape per object. (OBJ,
    not PLY: SAPIEN's PLY reader crashed on some of trimesh's binary PLY boxes.)"""
    lines, offset = [], 1
    for i, hull in enumerate(hulls):
        lines.append(f"o hull_{i}")
        lines += [f"v {x:.7g} {y:.7g} {z:.7g}" for x, y, z in hull.vertices]
        lines += [f"f {a + offset} {b + offset} {c + offset}" for a, b, c in hull.faces]
        offset += len(hull.vertices)
    return "\n".join(lines) + "\n"


def _write_hulls(hulls, target: Path) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(f".{os.getpid()}.{os.urandom(4).hex()}.tmp")
    tmp.write_text(hulls_obj_text(hulls))
    tmp.replace(target)


def _with_preprocess_on(params: CoacdParams) -> CoacdParams:
    return CoacdParams(**{**asdict(params), "preprocess_mode": "on"})


def _decompose(mesh_file: str, out_file: str, params: CoacdParams) -> int:
    """Write CoACD's hulls of ``mesh_file`` as one OBJ, a hull an object; returns their count."""
    import coacd
    import numpy as np
    import trimesh

    mesh = _load_mesh(mesh_file)
    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)), merge=True,
                            pca=False, **asdict(params))
    hulls = [trimesh.Trimesh(v, f) for v, f in parts]
    if not hulls:
        raise ValueError(f"CoACD returned no hull for {mesh_file}")
    Path(out_file).write_text(hulls_obj_text(hulls))
    return len(hulls)


def main(argv: list[str]) -> int:
    mesh_file, out_file, params = argv
    n = _decompose(mesh_file, out_file, CoacdParams(**json.loads(params)))
    print(f"{n} hulls")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
