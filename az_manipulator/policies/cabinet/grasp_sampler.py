"""Antipodal grasps from the handle's own points (world frame, a closed front facing -x).

    merged handle points -> PCA normals (k nearest neighbours) -> seeded point pairs whose line
    lies within the friction cone of both normals and fits the fingers -> approach (+x, or
    tilted so it stays square to the closing line, within a bound) -> TCP depth (hook or pinch,
    kept off the front face) -> ranked by :func:`grasp_score`, near-duplicates suppressed.

Too few points (or no antipodal pair) gives the axis-aligned candidates of
:func:`~.perception.axis_aligned_candidates`, each labelled ``fallback(<why>)``: a knob seen
as 3 pixels has no normals worth fitting, and the caller can see which it got.

Pure numpy + scipy's cKDTree. The same inputs give the same candidates (the pair sampling is
seeded by the config, not by the clock).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from az_manipulator.policies.cabinet.config import AntipodalParams, GraspParams

X_AXIS = np.array([1.0, 0.0, 0.0])  # the approach into a closed front
NMS_POOL = 256  # the best this many pairs are searched for distinct grasps (many pairs repeat one)


def strided(pts: np.ndarray, max_points: int) -> np.ndarray:
    """At most ``max_points`` rows, evenly strided (deterministic; keeps the cloud's spread)."""
    if len(pts) <= max_points:
        return pts
    return pts[np.linspace(0, len(pts) - 1, max_points).astype(int)]


def surface_normals(pts: np.ndarray, k: int, orient_k: int, max_neighbour_m: float,
                    min_spread_ratio: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(outward unit normals (N, 3), surface variation (N,), usable (N,) bool) by PCA of each
    point's ``k`` nearest neighbours.

    Outward: away from the mean of the ``orient_k`` nearest points, the part's local core (a
    small neighbourhood's mean lies almost on the surface, and at a silhouette, where only one
    side is seen, to one side of it); where that is undecided (a flat patch), towards -x, where
    the cameras look from. Surface variation ``l0 / (l0 + l1 + l2)`` is 0 on a plane and 1/3 on
    an isotropic blob. Unusable: a point whose k-th neighbour is farther than
    ``max_neighbour_m`` (a stray merged from another viewpoint), or whose neighbours lie on a
    line (``l1 / l2 < min_spread_ratio``: one scan stripe of a far, sparse view, which fixes no
    normal about it)."""
    k, orient_k = min(k, len(pts)), min(max(orient_k, k), len(pts))
    dist, idx = cKDTree(pts).query(pts, k=orient_k)
    nbrs = pts[idx[:, :k]]  # (N, k, 3)
    d = nbrs - nbrs.mean(axis=1)[:, None, :]
    cov = np.einsum("nki,nkj->nij", d, d) / k
    evals, evecs = np.linalg.eigh(cov)  # ascending
    normals = evecs[:, :, 0]
    variation = evals[:, 0] / np.maximum(evals.sum(axis=1), 1e-18)
    core = pts[idx].mean(axis=1)
    side = np.einsum("ni,ni->n", normals, pts - core)
    undecided = np.abs(side) < 1e-3 * np.sqrt(np.maximum(evals[:, 2], 1e-18))
    side = np.where(undecided, -normals[:, 0], side)
    normals = normals * np.where(side < 0, -1.0, 1.0)[:, None]
    usable = (dist[:, k - 1] <= max_neighbour_m) & (evals[:, 1] >= min_spread_ratio * evals[:, 2])
    return normals, variation, usable


def in_plane_long_axis(pts: np.ndarray) -> np.ndarray:
    """The handle's long axis in the front (y-z) plane: the principal direction of its points
    there (a tilted bar gets its own direction, not the nearer of y and z)."""
    yz = pts[:, 1:] - pts[:, 1:].mean(axis=0)
    _, vecs = np.linalg.eigh(yz.T @ yz)
    return np.array([0.0, vecs[0, 1], vecs[1, 1]])


def sample_pairs(n: int, max_pairs: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs i < j: all of them when there are at most ``max_pairs``, else that many drawn."""
    if n * (n - 1) // 2 <= max_pairs:
        i, j = np.triu_indices(n, k=1)
        return i, j
    i = rng.integers(0, n, max_pairs)
    j = rng.integers(0, n - 1, max_pairs)
    j = j + (j >= i)  # never i itself
    return np.minimum(i, j), np.maximum(i, j)


def grasp_score(centre_dist_m: np.ndarray, cone_use: np.ndarray, cross: np.ndarray, no_room: np.ndarray,
                ap: AntipodalParams, cross_weight_m: float) -> np.ndarray:
    """The ranking (lower is better), in metres as if that far from the handle's centre:

    - ``centre_dist_m``: the grasp centre's distance to the handle's centre in the front plane
      (the seed's ranking: a pull off-centre twists the part);
    - ``antipodal_weight_m * cone_use``: how much of the friction cone the worse contact uses
      (0: the closing line along both normals, 1: at the cone's edge); a hidden far contact
      (:func:`inferred_pairs`) adds ``hidden_contact_m``;
    - ``cross_weight_m * cross``: ``|closing . long axis|``, fingers closing along the handle
      rather than across it (a knob: along the non-preferred direction);
    - ``no_room_m * no_room``: a hook grasp with no room behind the part (it becomes a pinch).
    """
    return centre_dist_m + ap.antipodal_weight_m * cone_use + cross_weight_m * cross + ap.no_room_m * no_room


def seen_pairs(p: np.ndarray, n: np.ndarray, cfg: GraspParams) -> tuple[np.ndarray, ...]:
    """Antipodal pairs of seen points: (middle, closing direction i->j, width, worse cone angle)."""
    ap = cfg.antipodal
    i, j = sample_pairs(len(p), ap.max_pairs, np.random.default_rng(ap.seed))
    d = p[j] - p[i]
    w = np.linalg.norm(d, axis=1)
    ok = (w >= ap.min_width_m) & (w <= cfg.max_opening_m)
    i, j, d, w = i[ok], j[ok], d[ok], w[ok]
    d = d / w[:, None]
    # Outward normals: the finger at i pushes along +d (into the part, against n_i), the one at
    # j along -d; each force must lie inside its contact's friction cone.
    cos_worst = np.minimum(-np.einsum("ni,ni->n", n[i], d), np.einsum("ni,ni->n", n[j], d))
    # The approach stays square to the closing line: that line may leave the front plane only
    # as far as the approach may tilt away from +x.
    ok = (cos_worst >= np.cos(ap.friction_cone_rad)) & (np.abs(d[:, 0]) <= np.sin(ap.max_tilt_rad))
    i, j, d, w = i[ok], j[ok], d[ok], w[ok]
    return (p[i] + p[j]) / 2, d, w, np.arccos(np.clip(cos_worst[ok], -1.0, 1.0))


def inferred_pairs(p: np.ndarray, n: np.ndarray, cfg: GraspParams) -> tuple[np.ndarray, ...]:
    """Pairs whose second contact is hidden: the cameras see a handle from the front and above,
    so a bar's top shows but its underside does not. From each seen side contact (normal within
    ``max_tilt_rad`` of the front plane) the fingers close along -normal (in the front plane,
    approaching along +x); the far contact is
    taken at the part's extent that way, over the points within ``slab_m / 2`` of the closing
    line's plane (assumed antipodal: it ranks ``hidden_contact_m`` worse than a seen one).
    (middle, closing direction, width, 0 cone angle)."""
    ap = cfg.antipodal
    side = np.flatnonzero(np.abs(n[:, 0]) <= np.sin(ap.max_tilt_rad))
    side = strided(side, ap.max_side_contacts)
    if len(side) == 0:
        z = np.zeros((0, 3))
        return z, z, np.zeros(0), np.zeros(0)
    # Closing into the part along -normal, in the front plane: the far contact is a guess, so
    # the normal's small x part (noise, mostly) does not tilt the approach off +x.
    c = -n[side]
    c[:, 0] = 0.0
    c /= np.linalg.norm(c, axis=1, keepdims=True)
    e = np.cross(X_AXIS, c)  # along the part at the contact
    rel = p[None, :, :] - p[side][:, None, :]  # (S, N, 3)
    t = np.einsum("snk,sk->sn", rel, c)
    in_slab = np.abs(np.einsum("snk,sk->sn", rel, e)) <= cfg.slab_m / 2
    w = np.where(in_slab, t, -np.inf).max(axis=1)
    ok = (w >= ap.min_width_m) & (w <= cfg.max_opening_m)
    c, w = c[ok], w[ok]
    return p[side[ok]] + c * (w[:, None] / 2), c, w, np.zeros(len(w))


def antipodal_candidates(handle, handle_pts: np.ndarray, cfg: GraspParams, round_ratio: float,
                         make_candidate, fallback) -> list:
    """Ranked antipodal grasps on ``handle_pts`` (see the module doc); ``make_candidate(position,
    closing, approach, score, label, room_to_hook)`` builds one, ``fallback(reason)`` gives the
    labelled axis-aligned ones."""
    ap = cfg.antipodal
    pts = np.asarray(handle_pts, dtype=np.float64)
    if len(pts) < ap.min_points:
        return fallback(f"{len(pts)} points < {ap.min_points}")
    pts = strided(pts, ap.max_points)
    normals, variation, usable = surface_normals(pts, ap.normal_k, ap.orient_k, ap.max_neighbour_m, ap.min_spread_ratio)
    keep = np.flatnonzero(usable & (variation <= ap.max_variation))
    if len(keep) < max(2, ap.min_normal_fraction * len(pts)):
        # A sparse far view (scan stripes a centimetre apart): the few normals it has are noise.
        return fallback(f"{len(keep)} of {len(pts)} points with a normal")
    p, n = pts[keep], normals[keep]
    seen, hidden = seen_pairs(p, n, cfg), inferred_pairs(p, n, cfg)
    mid, d, w, worst = (np.concatenate([a, b]) for a, b in zip(seen, hidden))
    is_hidden = np.arange(len(w)) >= len(seen[2])
    if len(w) == 0:
        return fallback("no antipodal pair")
    # A pair's two orderings are one grasp: the closing axis with a fixed sign.
    d = d * np.where(d[:, 1] + 1e-9 * d[:, 2] < 0, -1.0, 1.0)[:, None]

    if handle.is_round(round_ratio):  # a knob: the configured closing first; its perpendicular plays the long axis
        long_axis = np.array([0.0, 0.0, 1.0]) if cfg.knob_closing == "horizontal" else np.array([0.0, 1.0, 0.0])
        cross_weight = ap.knob_cross_weight_m
    else:
        long_axis, cross_weight = in_plane_long_axis(pts), cfg.cross_penalty_m
    centre_dist = np.hypot(mid[:, 1] - handle.centroid[1], mid[:, 2] - handle.centroid[2])
    cross = np.abs(d @ long_axis)
    cone_use = worst / ap.friction_cone_rad + is_hidden * (ap.hidden_contact_m / max(ap.antipodal_weight_m, 1e-9))
    score = grasp_score(centre_dist, cone_use, cross, np.zeros(len(w)), ap, cross_weight)

    chosen = suppress_duplicates(np.argsort(score, kind="stable"), mid, d, ap, 2 * cfg.max_candidates)
    out = []
    for k in chosen:
        approach = X_AXIS - d[k] * d[k, 0]
        approach /= np.linalg.norm(approach)
        position, room = tcp_position(mid[k], w[k], approach, pts, handle.face_x_m, cfg)
        no_room = float(cfg.style == "hook" and not room)
        s = float(grasp_score(centre_dist[k], cone_use[k], cross[k], no_room, ap, cross_weight))
        tilt = np.degrees(np.arccos(np.clip(approach[0], -1.0, 1.0)))
        label = (f"antipodal{'-inferred' if is_hidden[k] else ''} w{w[k] * 1000:.0f}mm "
                 f"c({d[k, 1]:+.2f},{d[k, 2]:+.2f}) @({mid[k, 1]:+.3f},{mid[k, 2]:+.3f}) tilt{tilt:.0f}")
        out.append(make_candidate(position, d[k].copy(), approach, s, label, cfg.style == "hook" and room))
    out.sort(key=lambda g: g.score)
    return out[:cfg.max_candidates]


def suppress_duplicates(order: np.ndarray, mid: np.ndarray, closing: np.ndarray, ap: AntipodalParams,
                        limit: int) -> list[int]:
    """Best-first indices, skipping a grasp within ``nms_m`` and ``nms_rad`` of one kept: many
    pairs on one bar describe nearly the same grasp, and a retry should try a different one."""
    kept: list[int] = []
    cos_nms = np.cos(ap.nms_rad)
    for k in order[:NMS_POOL]:
        if kept:
            near = np.linalg.norm(mid[kept] - mid[k], axis=1) < ap.nms_m
            same = np.abs(closing[kept] @ closing[k]) > cos_nms
            if (near & same).any():
                continue
        kept.append(int(k))
        if len(kept) >= limit:
            break
    return kept


def tcp_position(mid: np.ndarray, width_m: float, approach: np.ndarray, pts: np.ndarray, face_x_m: float,
                 cfg: GraspParams) -> tuple[np.ndarray, bool]:
    """TCP on the approach line through the pair's middle, and whether a hook has room.

    The part between the fingers: points within half the span plus ``slab_m`` of that line; its
    seen front (5th percentile along the approach). Hook: pads ``hook_behind_m`` behind the rear,
    the rear taken a span behind the seen front (a bar is about as deep as it is wide). Pinch:
    the pads on the contacts, ``depth_m`` deeper. Either way at most ``face_x - face_clearance_m``
    in x (the fingertips stay off the front) and never in front of the part's seen front."""
    rel = pts - mid
    along = rel @ approach
    off = np.linalg.norm(rel - np.outer(along, approach), axis=1)
    local = along[off <= width_m / 2 + cfg.slab_m]
    front = float(np.percentile(local, 5)) if len(local) else 0.0
    want = front + width_m + cfg.hook_behind_m if cfg.style == "hook" else cfg.depth_m
    limit = (face_x_m - cfg.face_clearance_m - mid[0]) / max(approach[0], 1e-6)
    s = max(min(want, limit), front)
    return mid + approach * s, bool(want <= limit)
