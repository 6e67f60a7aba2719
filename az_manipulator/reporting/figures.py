"""``az-manipulator render``: the paper's explanatory figures, from recorded fixtures or a live
episode. Each writes one PNG.

    az-manipulator render handles  [--fixture F] --out handles.png   handle points merged over steps
    az-manipulator render grasps   [--fixture F] --out grasps.png    the policy's grasp candidates
    az-manipulator render chair    [--fixture F] --out chair.png     backrest PCA, centre, mean, truth
    az-manipulator render rim      [--fixture F] --out rim.png       bucket rim slice
    az-manipulator render keyframes --env ENV [--level L] [--objects SOURCE [--model ID]] --out strip.png
                                                                    live episode key frames
    az-manipulator render trees --out DIR [--config default]        each task policy's behavior tree
    az-manipulator render cabinets [--split test] --out cab.png    the generator's cabinets, targets opened
    az-manipulator render all --out DIR                             every fixture figure
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..policies.bucket.perception import bucket_points, estimate_rim  # noqa: E402
from ..policies.chair.perception import chair_points, estimate_chair_frame  # noqa: E402
from ..perception.fixtures import fixture_paths, load_fixture  # noqa: E402
from ..evaluation.cli import camera_size_arg, positive_scale_arg  # noqa: E402
from ..policies.cabinet.config import CabinetPolicyConfig  # noqa: E402
from ..policies.cabinet.episode import CabinetEpisode  # noqa: E402
from ..policies.cabinet.perception import target_points  # noqa: E402
from ..policies.cabinet.policy import HANDLE, LINK  # noqa: E402
from ..sim.objects.partnet import ModelError  # noqa: E402
from ..sim.objects.sources import ObjectSourceError, check_object_source  # noqa: E402

TASK_OF_FIGURE = {"handles": "OpenCabinetDrawer", "grasps": "OpenCabinetDoor", "chair": "PushChair",
                  "rim": "MoveBucket"}


def _fixture(path, task: str):
    if path is not None:
        return load_fixture(path)
    paths = fixture_paths(task, "test")
    if not paths:
        raise FileNotFoundError(f"no {task} test fixtures; record some with `az-manipulator record`")
    return load_fixture(paths[0])


def _accumulate(fx, variant: str = "default", sampler: str | None = None) -> tuple[CabinetEpisode, list[np.ndarray]]:
    """The cabinet policy's own perception over the fixture's approach frames: its episode
    state (merged handle, estimate, grasp candidates) and the handle points of each step
    (``sampler``: that ``grasp.sampler`` instead of the variant's)."""
    cfg = CabinetPolicyConfig.load(fx.task, variant)
    if sampler is not None:
        cfg = dataclasses.replace(cfg, grasp=dataclasses.replace(cfg.grasp, sampler=sampler))
    episode, per_step = CabinetEpisode(cfg, "drawer" if fx.task == "OpenCabinetDrawer" else "door"), []
    for frame in fx.frames_of("approach"):
        handle, link = target_points(frame.obs["pointcloud"], HANDLE, LINK)
        per_step.append(handle)
        episode.update(handle, link)
    return episode, per_step


def _front_view(ax, pts, **kw):
    """Cabinet fronts face -x: look along +x, y to the right, z up."""
    return ax.scatter(pts[:, 1], pts[:, 2], **kw)


def handles(fx, out: Path) -> Path:
    episode, per_step = _accumulate(fx)
    est = episode.handle
    fig, ax = plt.subplots(figsize=(6, 4.2))
    cmap = plt.get_cmap("viridis")
    for k, pts in enumerate(per_step):
        if len(pts):
            _front_view(ax, pts, s=6, color=cmap(k / max(1, len(per_step) - 1)), label=f"step {k}: {len(pts)} pts")
    truth = fx.frames_of("approach")[-1].truth["handle_centroid"]
    if est is not None:
        ax.scatter(est.centroid[1], est.centroid[2], marker="x", s=120, c="red", label="estimated centroid")
    ax.scatter(truth[1], truth[2], marker="+", s=160, c="black", label="true centroid")
    ax.set_xlabel("y (m)")
    ax.set_ylabel("z (m)")
    ax.set_aspect("equal", adjustable="datalim")
    shape = est.shape(episode.cfg.handle.round_ratio) if est is not None else "not seen"
    ax.set_title(f"{fx.meta['model_id']}: handle points merged over steps ({shape})", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return _save(fig, out)


def grasps(fx, out: Path) -> Path:
    """The grasp candidates of both samplers on one fixture: axis-aligned (the seed's) and
    antipodal (point pairs on the handle's own surface, :mod:`~..policies.cabinet.grasp_sampler`)."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True, sharey=True)
    for ax, sampler in zip(axes, ("axis_aligned", "antipodal")):
        episode, _ = _accumulate(fx, sampler=sampler)
        cands = episode.grasps
        span = episode.cfg.grasp.max_opening_m  # drawn: the fingers' widest span along the closing axis
        surf = episode.face_points.points
        if len(surf):
            _front_view(ax, surf[:: max(1, len(surf) // 3000)], s=1, c="0.8", label="door/drawer")
        _front_view(ax, episode.handle_points.points, s=5, c="tab:blue", label="handle")
        for i, g in enumerate(cands):
            half = g.closing_axis * span / 2
            a, b = g.position - half, g.position + half
            ax.plot([a[1], b[1]], [a[2], b[2]], "-", color="tab:red" if i < 3 else "tab:orange",
                    lw=2.5 if i < 3 else 1, label="top-3 grasps (closing direction)" if i == 0 else None)
            ax.scatter(g.position[1], g.position[2], s=12, c="k")
        ax.set_aspect("equal")
        ax.set_xlabel("y (m)")
        best = cands[0].label if cands else "none"
        ax.set_title(f"{sampler}: {len(cands)} candidates ({episode.cfg.grasp.style})\nbest: {best}", fontsize=8)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("z (m)")
    fig.suptitle(f"{fx.meta['model_id']}: grasp candidates of the two samplers", fontsize=9)
    return _save(fig, out)


def chair(fx, out: Path) -> Path:
    frame = fx.frames[0]
    pts = chair_points(frame.obs)
    base_xy = frame.obs["agent"][[24, 25]] if len(frame.obs["agent"]) == 68 else None
    est = estimate_chair_frame(pts, base_xy)
    truth = frame.truth["chair_centre"]
    fig, ax = plt.subplots(figsize=(5.5, 5))
    ax.scatter(pts[:, 0], pts[:, 1], s=1, c=pts[:, 2], cmap="viridis", label="chair points (colour: height)")
    if est.seen:
        c = est.centre_m
        for axis, name, col in ((est.backrest_axis, "backrest axis (PCA)", "tab:orange"),
                                (est.front_axis, "front axis", "tab:green")):
            ax.annotate("", xy=c[:2] + 0.3 * axis[:2], xytext=c[:2], arrowprops=dict(arrowstyle="->", color=col, lw=2))
            ax.plot([], [], color=col, label=name)
        ax.scatter(*c[:2], marker="x", s=140, c="red", label=f"estimated centre ({np.linalg.norm(c[:2] - truth[:2]) * 100:.1f} cm)")
        ax.scatter(*est.mean_m[:2], marker="s", s=60, facecolors="none", edgecolors="blue",
                   label=f"plain mean ({np.linalg.norm(est.mean_m[:2] - truth[:2]) * 100:.1f} cm)")
    ax.scatter(truth[0], truth[1], marker="+", s=200, c="black", label="true centre")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{fx.meta['model_id']}: chair frame from the backrest")
    ax.legend(fontsize=7, loc="best")
    return _save(fig, out)


def rim(fx, out: Path) -> Path:
    frame = fx.frames[0]
    pts = bucket_points(frame.obs)
    est = estimate_rim(pts)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
    if est.seen:
        in_slice = np.abs(pts[:, 2] - est.height_m) < 0.01
        d = np.linalg.norm(pts[:, :2] - est.centre_m[:2], axis=1)
        a1.scatter(d[~in_slice], pts[~in_slice, 2], s=1, c="0.6", label="bucket points")
        a1.scatter(d[in_slice], pts[in_slice, 2], s=3, c="tab:red", label="rim slice")
        a1.axhline(est.height_m, color="tab:red", lw=0.8)
        a1.axhline(float(frame.truth["rim_height"]), color="k", ls="--", lw=0.8, label="true rim height")
        a2.scatter(pts[in_slice, 0], pts[in_slice, 1], s=3, c="tab:red")
        t = np.linspace(0, 2 * np.pi, 200)
        for r in (est.radius_m - est.thickness_m / 2, est.radius_m + est.thickness_m / 2):
            a2.plot(est.centre_m[0] + r * np.cos(t), est.centre_m[1] + r * np.sin(t), "k-", lw=0.8)
        a2.set_aspect("equal")
        decision = "grasp" if est.graspable else "hug"
        a2.set_title(f"rim from above: thickness {est.thickness_m * 100:.1f} cm -> {decision}")
    a1.set_xlabel("distance from the rim centre (m)")
    a1.set_ylabel("z (m)")
    a1.legend(fontsize=7)
    a1.set_title(f"{fx.meta['model_id']}: highest well-filled z-slice")
    return _save(fig, out)


def keyframes(env_id: str, level: int, out: Path, policy_spec: str = "user_solution:UserPolicy",
              split: str = "test", max_frames: int = 6, camera_size=None, objects: str | None = None,
              object_scale: float | None = None, model_id: str | None = None) -> Path:
    """Run one episode and keep a third-person frame whenever the policy's active node changes.

    ``objects`` as ``eval --objects`` takes it; with a folder of real models ``model_id`` picks
    one (default: the folder's first), with the other sources it fixes the level's model. The
    env runs in the observation mode the policy declares (``obs_mode``, default point clouds)."""
    import az_manipulator  # noqa: F401
    from ..evaluation.envs import make_env
    from ..evaluation.policy_loading import load_policy_class
    from ..sim.objects.sources import MANISKILL, PROCEDURAL, ObjectSourceError, check_objects, folder_model_ids

    objects = check_objects(objects)
    if model_id is None and objects not in (PROCEDURAL, MANISKILL):
        model_id = folder_model_ids(objects)[0]
    cls = load_policy_class(policy_spec)
    policy = cls(env_id)
    obs_mode = getattr(policy, "obs_mode", "pointcloud")
    env = make_env(env_id, split, obs_mode, camera_size, True, objects, object_scale)
    try:
        u = env.unwrapped
        valid = [m.model_id for m in u.models]
        if model_id is not None and model_id not in valid:
            raise ObjectSourceError(f"--model {model_id!r} is not a model of {u.object_label}; valid: {valid}")
        obs, _ = env.reset(seed=level, options={"model_id": model_id} if model_id is not None else None)
        title = f"{u.TASK}, level {level}: model {u.model_id} ({u.object_label})"
        if hasattr(policy, "reset"):
            policy.reset()
        frames = [("initial", _frame(env))]
        last, done = None, False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.act(obs))
            done = terminated or truncated
            state = str(getattr(policy, "behavior_state", "") or "").split(" > ")[-1]
            if state and state != last:
                frames.append((f"step {info['elapsed_steps']}: {state}", _frame(env)))
                last = state
        frames.append((f"end: success={bool(info['success'])}", _frame(env)))
    finally:
        env.close()
    if len(frames) > max_frames:
        keep = np.linspace(0, len(frames) - 1, max_frames).round().astype(int)
        frames = [frames[i] for i in keep]
    fig, axes = plt.subplots(1, len(frames), figsize=(3.2 * len(frames), 3.1))
    for ax, (name, img) in zip(np.atleast_1d(axes), frames):
        ax.imshow(img)
        ax.set_title(name, fontsize=8)
        ax.axis("off")
    fig.suptitle(title, fontsize=9)
    return _save(fig, out)


def _frame(env) -> np.ndarray:
    img = env.unwrapped.render_rgb_array()
    img = img.cpu().numpy() if hasattr(img, "cpu") else np.asarray(img)
    return img[0] if img.ndim == 4 else img


def _save(fig, out: Path) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


FIXTURE_FIGURES = {"handles": handles, "grasps": grasps, "chair": chair, "rim": rim}


def trees(out_dir: Path, config: str = "default") -> list[Path]:
    """One picture per task policy: its behavior tree as built at reset (no simulator needed)."""
    from user_solution import TASK_POLICIES, UserPolicy

    from ..behavior.render import render_tree

    paths = []
    for env_id in TASK_POLICIES:
        policy = UserPolicy(env_id, config=config)
        name = env_id.split("-")[0]
        paths.append(render_tree(policy._impl.runner.tree, Path(out_dir) / f"tree_{name}_{config}.png",
                                 use_dot=False))
    return paths


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="az-manipulator render", description=__doc__.splitlines()[0])
    p.add_argument("figure", choices=[*FIXTURE_FIGURES, "keyframes", "trees", "cabinets", "all"])
    p.add_argument("--split", choices=("train", "test"), default="test", help="cabinets: the procedural split")
    p.add_argument("--fixture", type=Path, default=None, help="a recorded .npz (default: the first test fixture)")
    p.add_argument("--env", default=None, help="keyframes: the task id")
    p.add_argument("--level", type=int, default=0)
    p.add_argument("--policy", default="user_solution:UserPolicy")
    p.add_argument("--config", default="default", help="trees: the policy variant (paper|default)")
    p.add_argument("--objects", default="procedural", metavar="SOURCE",
                   help="keyframes: procedural (default, the test split), maniskill or a folder DIR of "
                        "PartNet-Mobility model folders, as for eval")
    p.add_argument("--object-scale", type=positive_scale_arg, default=None, metavar="S",
                   help="keyframes: scale of real models (default: the original challenge's mean of the task)")
    p.add_argument("--model", default=None, metavar="ID",
                   help="keyframes: the model to run (default: a folder's first model; otherwise the level's)")
    p.add_argument("--camera-size", type=camera_size_arg, default=None, metavar="WxH",
                   help="keyframes: camera resolution, for tests (default: the challenge's 400x160)")
    p.add_argument("--out", type=Path, required=True, help="PNG path (a folder for 'all' and 'trees')")
    args = p.parse_args(argv)
    try:
        if args.figure == "all":
            for name, fn in FIXTURE_FIGURES.items():
                print(fn(_fixture(None, TASK_OF_FIGURE[name]), args.out / f"{name}.png"))
        elif args.figure == "cabinets":
            from .cabinet_gallery import gallery
            print(gallery(args.out, args.split))
        elif args.figure == "trees":
            for path in trees(args.out, args.config):
                print(path)
        elif args.figure == "keyframes":
            if args.env is None:
                print("az-manipulator render keyframes: give --env", file=sys.stderr)
                return 2
            check_object_source(args.objects, [args.env], args.object_scale)
            print(keyframes(args.env, args.level, args.out, args.policy, camera_size=args.camera_size,
                            objects=args.objects, object_scale=args.object_scale, model_id=args.model))
        else:
            fx = _fixture(args.fixture, TASK_OF_FIGURE[args.figure])
            print(FIXTURE_FIGURES[args.figure](fx, args.out))
    except (FileNotFoundError, ObjectSourceError, ModelError) as err:
        print(f"az-manipulator render: {err}", file=sys.stderr)
        return 2
    return 0
