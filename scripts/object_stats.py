"""The objects side by side: what the procedural splits and a folder of real models look like to
the policies, measured the same way on both.

    python scripts/object_stats.py --task door --objects procedural:train procedural:test ../shared/partnet-dev/door
    python scripts/object_stats.py --task bucket --objects procedural:test ../shared/partnet-dev/bucket --csv out.csv

Each object is reset once per target (a cabinet: each target link of the model; a bucket: once)
with the robot at its start pose, and measured from the rendered challenge point cloud (what a
policy sees: the handle and target-link masks; a bucket's rim by the MoveBucket policy's own
estimator) plus the joint's limits and axis from the simulator. Handle geometry comes from the visible handle points, in the cabinet's frame (front
face towards -x): length = longest extent, thickness = shortest, standoff = how far the handle
stands out of the link's front face. A handle type: ``knob`` (length under
``KNOB_MAX_LENGTH_M``), ``flush`` (standoff under ``FLUSH_MAX_STANDOFF_M``), else ``bar``.

Prints one table (rows: quantities; columns: sources; cells: median [p10, p90], or counts),
then ``name: value unit`` lines and a one-line summary; ``--csv`` writes one row per object.
"""
from __future__ import annotations

import argparse
import csv
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("LP_NUM_THREADS", "1")

import numpy as np

TASK_ENVS = {"drawer": "OpenCabinetDrawer-v0", "door": "OpenCabinetDoor-v0", "bucket": "MoveBucket-v0"}
HANDLE_COL, LINK_COL = 0, 1  # cabinet seg columns: [handle, target link, robot]
KNOB_MAX_LENGTH_M = 0.05  # a handle shorter than this along its longest side is a knob
FLUSH_MAX_STANDOFF_M = 0.012  # a handle standing out less than this is flush (nothing to hook behind)
FLOOR_Z_M = 0.005  # object points: above the floor
CLUSTER_CELL_M = 0.02  # handle points on cells this size, 26-connected, give the handle count


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--task", required=True, choices=sorted(TASK_ENVS))
    p.add_argument("--objects", nargs="+", required=True,
                   help="sources: procedural:train, procedural:test, or a folder of PartNet-Mobility models")
    p.add_argument("--camera-size", default=None, help="WxH (default: the challenge's 400x160)")
    p.add_argument("--max-objects", type=int, default=None, help="at most this many objects per source")
    p.add_argument("--csv", default=None, help="write one row per measured object here")
    return p.parse_args(argv)


def source_kwargs(source: str) -> tuple[str, dict]:
    """A label and the env kwargs of one source."""
    if source.startswith("procedural:"):
        split = source.split(":", 1)[1]
        if split not in ("train", "test"):
            raise SystemExit(f"object_stats: unknown split {split!r} in {source!r}; use procedural:train or procedural:test")
        return source, dict(split=split)
    folder = Path(source)
    if not folder.is_dir():
        raise SystemExit(f"object_stats: {source!r} is neither procedural:train|test nor a folder")
    return f"real:{folder.name}", dict(objects=str(folder))


# ----------------------------------------------------------------------------------- measures
def extents_pca(points: np.ndarray) -> np.ndarray:
    """Robust extents (p98 - p2) of ``points`` along their principal axes, longest first."""
    centred = points - points.mean(0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    proj = centred @ vt.T
    return np.sort(np.percentile(proj, 98, axis=0) - np.percentile(proj, 2, axis=0))[::-1]


def count_clusters(points: np.ndarray, cell_m: float) -> int:
    """Connected groups of occupied grid cells (26-neighbourhood), as the policies cluster."""
    from az_manipulator.perception.cloud import cluster_labels

    if len(points) == 0:
        return 0
    clusters = cluster_labels(points, cell_m)
    return 1 if clusters is None else clusters[1]


def handle_type(length_m: float, standoff_m: float) -> str:
    if length_m < KNOB_MAX_LENGTH_M:
        return "knob"
    return "flush" if standoff_m < FLUSH_MAX_STANDOFF_M else "bar"


def object_points(pc: dict, robot_col: int) -> np.ndarray:
    """Points of everything but the robot and the floor."""
    xyz, seg = pc["xyz"], pc["seg"]
    keep = ~seg[:, robot_col].astype(bool) & (xyz[:, 2] > FLOOR_Z_M) & np.all(np.isfinite(xyz), axis=1)
    return xyz[keep]


def hinge_side(env, u) -> str:
    """Where a door's hinge is relative to the door: left / right / bottom / top (seen from the front, -x)."""
    pose = u.target_joint.get_global_pose()
    axis = pose.to_transformation_matrix()[:3, 0]
    hinge_p = np.asarray(pose.p, float)
    from az_manipulator.sim.single import only

    link = only(u.target_link)
    # The door's mass centre, not its link frame: a link frame may lie on the hinge line itself.
    centre = np.asarray((link.get_pose() * link.cmass_local_pose).p, float)
    if abs(axis[2]) > 0.7:  # vertical axis: a side hinge
        return "right" if hinge_p[1] < centre[1] else "left"  # seen from -x, +y is on the left
    return "bottom" if hinge_p[2] < centre[2] else "top"


def measure_cabinet(env, obs, task: str) -> dict:
    u = env.unwrapped
    pc = obs["pointcloud"]
    seg = pc["seg"].astype(bool)
    xyz = pc["xyz"]
    handle = xyz[seg[:, HANDLE_COL]]
    link = xyz[seg[:, LINK_COL] & ~seg[:, HANDLE_COL]]
    body = object_points(pc, robot_col=2)
    lo, hi = (float(v) for v in u.target_limits)
    row = dict(model=u.model_id, target=u.target_link.name, handle_points=len(handle), link_points=len(link),
               size_max_m=float(np.max(np.ptp(body, axis=0))) if len(body) else np.nan,
               height_m=float(np.max(body[:, 2])) if len(body) else np.nan,
               handle_count=count_clusters(handle, CLUSTER_CELL_M))
    row["range"] = hi - lo  # rad for a door, m for a drawer
    if len(handle) >= 5:
        ext = extents_pca(handle)
        face_x = float(np.percentile(link[:, 0], 2)) if len(link) else float(np.max(handle[:, 0]))
        standoff = max(0.0, face_x - float(np.percentile(handle[:, 0], 2)))
        row.update(handle_length_m=float(ext[0]), handle_thickness_m=float(ext[-1]), handle_standoff_m=standoff,
                   handle_z_m=float(np.median(handle[:, 2])), handle_type=handle_type(float(ext[0]), standoff))
    else:
        row.update(handle_length_m=np.nan, handle_thickness_m=np.nan, handle_standoff_m=np.nan,
                   handle_z_m=np.nan, handle_type="unseen")
    if task == "door":
        row["hinge"] = hinge_side(env, u)
    return row


def measure_bucket(env, obs) -> dict:
    """The rim as the MoveBucket policy perceives it (its own estimator), and the bucket's top."""
    from az_manipulator.perception.config import default_config
    from az_manipulator.policies.bucket.perception import bucket_points, default_perception, estimate_rim
    from az_manipulator.sim.single import only

    u = env.unwrapped
    pts = bucket_points(obs)  # the policy's own cut
    rim = estimate_rim(pts, default_config().rim, default_perception().rim_min_sectors)  # ... and its rim rule
    mass_kg = sum(link.get_mass() for link in only(u.bucket).get_links())  # what the arms must lift
    row = dict(model=u.model_id, target="bucket", object_points=len(pts), mass_kg=float(mass_kg),
               top_m=float(np.max(pts[:, 2])) if len(pts) else np.nan, rim_seen=bool(rim.seen))
    row.update(rim_height_m=rim.height_m, rim_diameter_m=2 * rim.radius_m, rim_thickness_m=rim.thickness_m,
               rim_graspable=bool(rim.graspable) if rim.seen else "unseen")
    return row


# ----------------------------------------------------------------------------------- running
def targets_of(u) -> int:
    return len(getattr(u, "target_link_names", [None]))


def measure_source(task: str, source: str, camera_size, max_objects) -> tuple[str, list[dict]]:
    import gymnasium as gym

    import az_manipulator  # noqa: F401 - registers the envs

    label, kwargs = source_kwargs(source)
    if camera_size:
        kwargs["camera_size"] = camera_size
    env = gym.make(TASK_ENVS[task], obs_mode="pointcloud", **kwargs)
    u = env.unwrapped
    models = [m.model_id for m in u.models][:max_objects]
    rows = []
    for i, model_id in enumerate(models):
        try:
            obs, _ = env.reset(seed=0, options={"model_id": model_id})
        except Exception as err:  # noqa: BLE001 - a model that cannot load is reported and skipped
            print(f"  {label} {model_id}: not measured ({type(err).__name__}: {str(err).splitlines()[0][:120]})",
                  file=sys.stderr)
            continue
        n = targets_of(u) if task != "bucket" else 1
        for k in range(n):
            if task != "bucket":  # each target link once (a level's own draw may pick any of them)
                u.fixed_link_index = k
                obs, _ = env.reset(seed=0, options={"model_id": model_id})
            row = measure_bucket(env, obs) if task == "bucket" else measure_cabinet(env, obs, task)
            rows.append({"source": label, **row})
        u.fixed_link_index = None
        print(f"  {label}: {i + 1}/{len(models)} objects", file=sys.stderr, flush=True)
    env.close()
    return label, rows


def summary_cell(values) -> str:
    v = np.asarray([x for x in values if isinstance(x, (int, float)) and np.isfinite(x)], float)
    if len(v) == 0:
        return "-"
    fmt = (lambda x: f"{x:.0f}") if np.all(v == np.round(v)) else (lambda x: f"{x:.3f}")  # counts: whole numbers
    return f"{fmt(np.median(v))} [{fmt(np.percentile(v, 10))}, {fmt(np.percentile(v, 90))}]"


def count_cell(values) -> str:
    kinds, counts = np.unique([str(v) for v in values], return_counts=True)
    return ", ".join(f"{k} {c}" for k, c in zip(kinds, counts))


NUMERIC = {"drawer": ["size_max_m", "height_m", "range", "handle_points", "link_points", "handle_length_m",
                      "handle_thickness_m", "handle_standoff_m", "handle_z_m", "handle_count"],
           "door": ["size_max_m", "height_m", "range", "handle_points", "link_points", "handle_length_m",
                    "handle_thickness_m", "handle_standoff_m", "handle_z_m", "handle_count"],
           "bucket": ["top_m", "rim_height_m", "rim_diameter_m", "rim_thickness_m", "object_points", "mass_kg"]}
CATEGORIES = {"drawer": ["handle_type"], "door": ["handle_type", "hinge"], "bucket": ["rim_graspable"]}
UNITS = {"range": {"drawer": "m (travel)", "door": "rad"}}


def print_table(task: str, by_source: dict[str, list[dict]]) -> None:
    labels = list(by_source)
    print(f"| {task} | " + " | ".join(f"{k} ({len(by_source[k])})" for k in labels) + " |")
    print("|---" * (len(labels) + 1) + "|")
    for name in NUMERIC[task]:
        shown = f"range {UNITS['range'][task]}" if name == "range" else name
        print(f"| {shown} | " + " | ".join(summary_cell(r.get(name) for r in by_source[k]) for k in labels) + " |")
    for name in CATEGORIES[task]:
        print(f"| {name} | " + " | ".join(count_cell(r.get(name) for r in by_source[k]) for k in labels) + " |")


def main(argv=None) -> int:
    args = parse_args(argv)
    camera = tuple(int(v) for v in args.camera_size.lower().split("x")) if args.camera_size else None
    by_source: dict[str, list[dict]] = {}
    for source in args.objects:
        label, rows = measure_source(args.task, source, camera, args.max_objects)
        by_source[label] = rows
    print_table(args.task, by_source)
    if args.csv:
        names = sorted({k for rows in by_source.values() for r in rows for k in r})
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=names)
            w.writeheader()
            for rows in by_source.values():
                w.writerows(rows)
    for label, rows in by_source.items():
        for name in NUMERIC[args.task]:
            v = [r[name] for r in rows if isinstance(r.get(name), (int, float)) and np.isfinite(r[name])]
            if v:
                print(f"{label}.{name}_median: {np.median(v):.4g} {'m' if name.endswith('_m') else ''}".rstrip())
    total = sum(len(r) for r in by_source.values())
    print(f"object_stats {args.task}: {total} objects measured over {len(by_source)} sources")
    return 0


if __name__ == "__main__":
    sys.exit(main())
