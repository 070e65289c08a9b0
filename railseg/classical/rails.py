"""Rails: head candidates above the local bed, seeds by a gauge-paired Hough, tracking, labels.

1. Candidates: points 0.10-0.32 m above the bed level (a low quantile per 1 m cell), in cells
   that are not slopes.
2. Seeds: per block (two grids, half a block apart), a Hough over headings scores pairs of
   candidate lines ``rails.gauge`` + ``head_width`` apart (1.507 m at standard gauge).
3. Tracks: :func:`railseg.classical.tracker.follow_both` from the best unexplained seeds,
   kept when long enough and found on ``rails.min_confidence`` of their steps; each track's
   gauge is then measured (:mod:`railseg.classical.gauge`), and a warning says when it
   disagrees with the setting.
4. Labels: every point within the rail's cross-section (head, web, foot) of a fitted rail.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import uniform_filter1d
from scipy.spatial import cKDTree

from railseg.classical.corridor import Corridor
from railseg.classical.gauge import measure_gauge
from railseg.classical.rails_config import RailsConfig
from railseg.classical.tracker import follow_both
from railseg.classical.tracks import Track, resample
from railseg.features import group_quantiles, occupied_cells

#: Height band (m above rail top) and reach (m from the axis) that can hold rail points.
RAIL_BAND, RAIL_REACH = 3.0, 3.5


def rail_candidates(xyz: np.ndarray, cfg: RailsConfig, ids: np.ndarray | None = None) -> np.ndarray:
    """Indices of possible rail-head points (``ids``: the points' ``cfg.cell`` cells)."""
    ids = occupied_cells(xyz, cfg.cell)[0] if ids is None else ids
    q = group_quantiles(ids, xyz[:, 2], [0.1, cfg.bed_quantile, 0.5])
    h = xyz[:, 2] - q[:, 1][ids]
    flat = (q[:, 2] - q[:, 0] < cfg.max_cell_spread)[ids]
    return np.flatnonzero((h > cfg.head_min) & (h < cfg.head_max) & flat)


def _wrapped(a: np.ndarray, pad: int) -> np.ndarray:
    """``a`` with ``pad`` columns wrapped around on each side (as :func:`numpy.roll` would)."""
    return np.concatenate([a[:, a.shape[1] - pad :], a, a[:, :pad]], axis=1)


def _paired(hist: np.ndarray, shift: int) -> np.ndarray:
    """min(hist[:, j - shift], hist[:, j + shift]) for every bin j (wrapped around)."""
    w = _wrapped(hist, shift)
    return np.minimum(w[:, : hist.shape[1]], w[:, 2 * shift :])


def find_seeds(p: np.ndarray, cfg: RailsConfig, bin_m: float = 0.04) -> list[tuple]:
    """(score, centre xy, unit direction) of gauge-paired line pairs, best first.

    The Hough runs per ``cfg.block`` square, on two grids half a block apart: a track that
    runs along one grid's block edge has its two rails in two blocks there, and both in one
    block of the other grid.
    """
    shift = int(round(cfg.half_span / bin_m))
    theta = np.radians(np.arange(0.0, 180.0, 1.0))
    normals = np.stack([-np.sin(theta), np.cos(theta)], 1)
    seeds = []
    if len(p) == 0:
        return seeds
    lo = np.floor(p[:, :2].min(axis=0) / cfg.block) * cfg.block
    for offset in (0.0, 0.5 * cfg.block):
        ids, blocks, _ = occupied_cells(p, cfg.block, lo - offset)  # blocks with candidates
        order = np.argsort(ids, kind="stable")
        bounds = np.searchsorted(ids[order], np.arange(len(blocks) + 1))
        for b in range(len(blocks)):
            sel = order[bounds[b] : bounds[b + 1]]
            if len(sel) >= max(4 * cfg.min_support, 2 * cfg.seed_min_score):
                seeds += _block_seeds(p[sel, :2], cfg, shift, theta, normals, bin_m)
    seeds.sort(key=lambda s: -s[0])
    return seeds


def _block_seeds(
    xy: np.ndarray,
    cfg: RailsConfig,
    shift: int,
    theta: np.ndarray,
    normals: np.ndarray,
    bin_m: float,
) -> list[tuple]:
    """Up to four seeds of one block's candidates (each rail of a pair needs
    ``seed_min_score`` points)."""
    half = cfg.half_span
    q = xy - xy.mean(axis=0)
    rho = q @ normals.T  # (n, T)
    nb = int(np.ceil(2 * np.abs(rho).max() / bin_m)) + 2 * shift + 4
    k = np.floor(rho / bin_m)
    k += np.arange(len(theta)) * float(nb) + nb // 2  # flat (theta, bin) index
    hist = np.bincount(k.astype(np.int64).ravel(), minlength=len(theta) * nb)
    hist = _wrapped(hist.reshape(len(theta), nb), 1)
    hist = hist[:, :-2] + hist[:, 1:-1] + hist[:, 2:]  # bins j-1, j, j+1
    if _paired(hist, shift).max() + 1e-6 < cfg.seed_min_score:
        return []  # the background subtraction only lowers the scores
    hist = hist.astype(float)
    hist -= uniform_filter1d(hist, 15, axis=1, mode="constant")
    np.maximum(hist, 0.0, out=hist)
    pair = _paired(hist, shift)
    seeds = []
    for _ in range(4):  # a few tracks per block
        ti, bi = np.unravel_index(np.argmax(pair), pair.shape)
        score = pair[ti, bi]
        if score < cfg.seed_min_score:
            break
        r0 = (bi - nb // 2 + 0.5) * bin_m
        on = np.abs(np.abs(rho[:, ti] - r0) - half) < 2 * bin_m
        t = np.array([np.cos(theta[ti]), np.sin(theta[ti])])
        along = np.median(q[on] @ t) if on.any() else 0.0
        c = xy.mean(axis=0) + r0 * normals[ti] + along * t
        seeds.append((float(score), c, t))
        pair[max(ti - 10, 0) : ti + 11, max(bi - shift, 0) : bi + shift + 1] = 0.0
    return seeds


def _to_track(rows: np.ndarray, cfg: RailsConfig) -> Track | None:
    ok = rows[:, 4] > 0
    if ok.sum() < 3:
        return None
    rows = rows.copy()
    for k in (2, 3):  # coasting rows take their neighbours' rail heights
        rows[:, k] = np.interp(np.arange(len(rows)), np.flatnonzero(ok), rows[ok, k])
    half = cfg.half_span
    axis = resample(np.column_stack([rows[:, :2], 0.5 * (rows[:, 2] + rows[:, 3])]), 1.0)
    cant = resample(np.column_stack([rows[:, :2], rows[:, 2] - rows[:, 3]]), 1.0)[:, 2]
    track = Track.from_axis(axis, half, confidence=float(ok.mean()))
    track.left[:, 2] += 0.5 * cant
    track.right[:, 2] -= 0.5 * cant
    keep = track.length >= cfg.min_length and track.confidence >= cfg.min_confidence
    return track if keep else None


def _smooth(values: np.ndarray, weights: np.ndarray, half: int) -> np.ndarray:
    k = np.ones(2 * half + 1)
    den = np.convolve(weights, k, "same")
    return np.where(den > 0, np.convolve(values * weights, k, "same") / np.maximum(den, 1e-9), 0)


def refine(track: Track, pts: np.ndarray, tree: cKDTree, cfg: RailsConfig) -> Track:
    """Move each rail line onto its own head points (lateral centre and top), smoothed."""
    for line in (track.left, track.right):
        tang = np.gradient(line[:, :2], axis=0)
        tang /= np.maximum(np.linalg.norm(tang, axis=1, keepdims=True), 1e-9)
        near = tree.query_ball_point(line[:, :2], 0.75)
        idx = np.unique(np.concatenate([np.asarray(i, dtype=np.int64) for i in near]))
        if len(idx) == 0:
            continue
        p = pts[idx]
        _, j = cKDTree(line[:, :2]).query(p[:, :2])
        rel = p - line[j]
        lat = tang[j, 0] * rel[:, 1] - tang[j, 1] * rel[:, 0]
        ok = (np.abs(lat) < cfg.fit_tol) & (np.abs(rel[:, 2]) < 0.06)
        m = len(line)
        w = np.bincount(j[ok], minlength=m).astype(float)
        dlat = _smooth(np.bincount(j[ok], lat[ok], m) / np.maximum(w, 1), w, 4)
        dz = _smooth(np.bincount(j[ok], rel[ok, 2], m) / np.maximum(w, 1), w, 4)
        line[:, 0] -= dlat * tang[:, 1]
        line[:, 1] += dlat * tang[:, 0]
        line[:, 2] += dz + cfg.top_offset
    track.axis = 0.5 * (track.left + track.right)
    return track


def _resolve(traced: list[np.ndarray], cfg: RailsConfig) -> list[Track]:
    """Keep the best-supported traces; cut others where they come within ``min_spacing``."""
    tracks: list[Track] = []
    for rows in sorted(traced, key=lambda r: -r[:, 4].sum()):
        if tracks:
            near = cKDTree(np.concatenate([t.axis[:, :2] for t in tracks]))
            free = near.query(rows[:, :2])[0] >= cfg.min_spacing
        else:
            free = np.ones(len(rows), bool)
        cuts = np.flatnonzero(np.diff(free.astype(np.int8))) + 1
        for piece in np.split(np.arange(len(rows)), cuts):
            if len(piece) and free[piece[0]]:
                track = _to_track(rows[piece], cfg)
                if track is not None:
                    tracks.append(track)
    return tracks


def density_scaled(ids: np.ndarray, cfg: RailsConfig) -> RailsConfig:
    """``cfg`` with its point-count thresholds scaled to the tile's density.

    ``ids`` are the points' compact ``cfg.cell`` cells (:func:`~railseg.features.occupied_cells`).

    The density is points per m2 of occupied ``cfg.cell`` cells, so that empty parts of a tile
    (water, outside the flight strips) do not count; a tile sparser than ``ref_density`` gets
    proportionally lower seed scores and support counts (down to ``min_density_scale``).
    """
    occupied = int(ids.max()) + 1 if len(ids) else 0
    rho = len(ids) / max(occupied * cfg.cell**2, 1e-9)
    s = max(min(rho / cfg.ref_density, 1.0), cfg.min_density_scale)
    if s >= 1.0:
        return cfg
    update = {"seed_min_score": cfg.seed_min_score * s}
    update["min_support"] = max(2, int(round(cfg.min_support * s)))
    return cfg.model_copy(update=update)


def detect_tracks(
    xyz: np.ndarray, cfg: RailsConfig, candidates: np.ndarray | None = None
) -> list[Track]:
    """Tracks (any number, any heading, curved, graded) in a local-coordinate tile.

    ``candidates``: the indices of the points that may be rail heads, instead of
    :func:`rail_candidates` (another labeller's rail points, to be checked for gauge-paired
    lines: :mod:`railseg.crosscheck`).
    """
    ids = occupied_cells(xyz, cfg.cell)[0]
    cfg = density_scaled(ids, cfg)
    cand = rail_candidates(xyz, cfg, ids) if candidates is None else np.asarray(candidates)
    if len(cand) < 4 * cfg.min_support:
        return []
    pts = np.asarray(xyz[cand], dtype=np.float64)
    tree = cKDTree(pts[:, :2])
    bounds = (pts[:, :2].min(axis=0), pts[:, :2].max(axis=0))
    traced: list[np.ndarray] = []
    for _, c, t in find_seeds(pts, cfg):
        if traced and min(cKDTree(r[:, :2]).query(c)[0] for r in traced) < 1.0:
            continue
        rows = follow_both(tree, pts, c, t, cfg, bounds)
        if (rows[:, 4] > 0).sum() >= 3:
            traced.append(rows)
    tracks = [refine(t, pts, tree, cfg) for t in _resolve(traced, cfg)]
    for t in tracks:
        t.gauge = measure_gauge(t, pts, tree, cfg)
    return tracks


def label_rails(
    xyz: np.ndarray, corridor: Corridor, cfg: RailsConfig, own: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Rail mask and confidence: points inside a fitted rail's cross-section (head to foot).

    Only the corridor's points near a track axis and its height are looked at, and of them
    only the first ``own`` when given (the rest is context, never labelled).
    """
    n = len(xyz)
    mask, conf = np.zeros(n, bool), np.zeros(n, np.float32)
    tracks = corridor.tracks
    if not tracks or n == 0:
        return mask, conf
    lines = [resample(r, 0.5) for t in tracks for r in (t.left, t.right)]
    verts = np.concatenate(lines)
    quality = np.concatenate(
        [np.full(len(lines[2 * i + k]), t.confidence) for i, t in enumerate(tracks) for k in (0, 1)]
    )
    tang = np.concatenate([np.gradient(ln, axis=0) for ln in lines])
    tang /= np.maximum(np.linalg.norm(tang[:, :2], axis=1, keepdims=True), 1e-9)
    # cheap preselection: points in 1 m cells that a rail passes through (whole metres from
    # an integer origin, so the cells do not depend on which points are in the pool)
    pool = corridor.near(RAIL_REACH, -RAIL_BAND, RAIL_BAND)
    if own is not None:
        pool = pool[: np.searchsorted(pool, own)]  # ascending indices
    if len(pool) == 0:
        return mask, conf
    lo = np.floor(xyz[pool, :2].min(axis=0))
    key = lambda xy: np.floor(xy - lo).astype(np.int64) @ np.array([1 << 20, 1])  # noqa: E731
    sub = pool[np.isin(key(xyz[pool, :2]), np.unique(key(resample(verts, 0.25)[:, :2])))]
    p = np.asarray(xyz[sub], np.float64)
    d, j = cKDTree(verts[:, :2]).query(p[:, :2])
    rel = p - verts[j]
    along = np.einsum("ij,ij->i", rel[:, :2], tang[j, :2])
    lateral = np.abs(tang[j, 0] * rel[:, 1] - tang[j, 1] * rel[:, 0])
    dz = rel[:, 2] - along * tang[j, 2]
    widths = np.array([w for w, _ in cfg.label_profile])
    depths = np.array([d for _, d in cfg.label_profile] + [-np.inf])
    depth = depths[np.searchsorted(widths, lateral)]
    inside = (dz >= -depth) & (dz <= cfg.label_above)
    inside &= np.abs(along) <= 0.5
    mask[sub[inside]] = True
    fit = np.exp(-0.5 * (lateral[inside] / widths[-1]) ** 2)
    conf[sub[inside]] = (quality[j[inside]] * (0.6 + 0.4 * fit)).astype(np.float32)
    return mask, conf
