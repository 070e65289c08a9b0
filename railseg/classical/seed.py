"""Seed 000's method, as published, so that its limits can be measured (``--variant seed``).

0. Hand crop (paper 5.1, optional): given track axis polylines (``corridor``, supplied by the
   caller: the paper's crop was cut by a person who knew where the track was; the evaluation
   passes the truth axes), only points within ``corridor_crop_m`` (5 m: the paper's 10 m wide
   corridor) of them are used and the rest are "other"; with several tracks, the union of the
   bands. Ground (class 2) is removed as in the paper (``remove_ground``; False keeps it: the
   paper's track bed survived its ground filter, its figures show the bed among the
   unclassified points, whereas class 2 in these tiles holds ballast and sleepers). The 9 m
   height of the paper's box is not applied (nothing above the wires is in these corridors).
   Without a corridor: the whole tile.
1. Coarse: median height of the non-ground points; track bed = median ± 0.5 m; contact band
   6.0-6.7 m and catenary band > 6.7 m above the bed top (catenary is not segmented).
2. Rails: spherical neighbourhoods (r 0.5 m, nearest 48) of the bed; where λ3 / (λ1+λ2+λ3) ≥
   ``lambda3``, the points above the neighbourhood's 90th height percentile (as published) are
   candidates. The bed is "fitted to the X axis" (rotation onto its major axis), RANSAC lines
   are extracted one by one, and lines whose mean y differ by the gauge (``rails.gauge``, 1.435
   m as published) ± ``gauge_tol`` are rails;
   labels return by point index (the inverse rotation).
3. Contact wires: DBSCAN clusters of the contact band whose points fit a parabola.

Numbers the paper gives: 0.5 m bed window, 6.0/6.7 m bands, λ3 0.07, the 90th percentile,
1.435 m. It gives none for r, the RANSAC inlier threshold, minimum line points, tolerance or
DBSCAN; those are chosen from the geometry, not tuned: r 0.5 m spans a rail and the ballast
beside it; inlier 0.05 m ≈ a 72 mm head ± noise; 60 points per line; tol 0.1 m (rail centre
lines are 1.507 m apart, so 0.1 leaves 0.03 m of slack); DBSCAN eps 1 m, 5 samples.

λ3: 0.07, normalised by the trace or raw (m², ≤ 0.003 here), selects nothing in these ALS tiles.
On the cropped dev corridors (seed 100, ground removed) the bed is ~98 % rail points and the
normalised λ3 of rail neighbourhoods has median 0.009 and 99th percentile 0.046, so 0.07 still
selects nothing; the default stays 0.02 (set before the crop existed, not re-tuned). There, rail
IoU was 0.000 at 0.02-0.07 and 0.019 at 0 (pooled, 6 tiles): the bed window misses graded
rails, 200 m lines do not fit curves, and the sparse candidates rarely make 60-point lines.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydantic import Field

from railseg import classes
from railseg.classical.labels import to_probs
from railseg.features import knn_neighbourhoods, padded_covariance
from railseg.section import Section


class SeedConfig(Section):
    """Seed 000's constants, as published (the eigenvalue is normalised by the trace)."""

    corridor_crop_m: float = Field(
        5.0, gt=0, description="half width of the hand crop around a supplied corridor (m)"
    )
    remove_ground: bool = Field(
        True,
        description="drop class 2 before the median height (the paper's ground filter); False: "
        "keep it (the paper's track bed survived its filter)",
    )
    bed_half: float = Field(0.5, description="track bed window around the median height (m)")
    contact_band: tuple[float, float] = Field((6.0, 6.7), description="contact band (m)")
    radius: float = Field(0.5, gt=0, description="spherical neighbourhood radius (m)")
    max_neighbours: int = Field(48, ge=4, description="neighbours per sphere (subsampled)")
    lambda3: float = Field(
        0.02, ge=0, description="normalised λ3 threshold (published 0.07 selects nothing in ALS)"
    )
    percentile: float = Field(90.0, description="height percentile within the neighbourhood")
    inlier: float = Field(0.05, gt=0, description="RANSAC line inlier threshold (m)")
    min_line_points: int = Field(60, ge=2, description="minimum points per RANSAC line")
    ransac_iters: int = Field(400, ge=1, description="RANSAC hypotheses per line")
    max_lines: int = Field(16, ge=1, description="lines extracted before stopping")
    gauge_tol: float = Field(0.1, gt=0, description="tolerance on the rails.gauge pairing (m)")
    dbscan_eps: float = Field(1.0, gt=0, description="DBSCAN epsilon for contact wires (m)")
    dbscan_min: int = Field(5, ge=1, description="DBSCAN minimum samples")
    min_wire_points: int = Field(20, ge=1, description="minimum points of a contact cluster")
    parabola_rms: float = Field(0.05, gt=0, description="max RMS of the parabola fit (m)")


CONFIDENCE = 0.6  # the seed has no fit-quality measure; a flat score for its labels


def corridor_crop(xy: np.ndarray, corridor: Sequence[np.ndarray], half: float) -> np.ndarray:
    """Mask of the points within ``half`` m (in plan) of any corridor polyline (the hand crop)."""
    from scipy.spatial import cKDTree

    dense = []
    for line in corridor:
        v = np.asarray(line, np.float64)[:, :2]
        for a, b in zip(v[:-1], v[1:], strict=True):
            k = max(int(np.ceil(np.linalg.norm(b - a) / 0.1)), 1)
            dense.append(a + np.linspace(0.0, 1.0, k, endpoint=False)[:, None] * (b - a))
        dense.append(v[-1:])
    d, _ = cKDTree(np.concatenate(dense)).query(
        np.asarray(xy, np.float64), distance_upper_bound=half, workers=2
    )
    return np.isfinite(d)


def coarse_seed(
    xyz: np.ndarray, classification: np.ndarray, sc: SeedConfig, keep: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Masks (bed, contact band, catenary band) of the kept points, from the median height."""
    keep = np.ones(len(xyz), bool) if keep is None else np.asarray(keep, bool)
    pool = keep.copy()
    if sc.remove_ground:
        pool &= np.asarray(classification) != 2  # ground filtered out, as in the seed
    if not pool.any():
        pool = keep
    if not pool.any():
        return pool, pool, pool
    med = float(np.median(xyz[pool, 2]))
    top = med + sc.bed_half
    z = xyz[:, 2]
    bed = pool & (z >= med - sc.bed_half) & (z < top)
    contact = pool & (z >= top + sc.contact_band[0]) & (z < top + sc.contact_band[1])
    catenary = pool & (z >= top + sc.contact_band[1])
    return bed, contact, catenary


def rail_candidates_seed(xyz: np.ndarray, bed: np.ndarray, sc: SeedConfig) -> np.ndarray:
    """Indices of points above the 90th percentile of neighbourhoods with large λ3."""
    idx_bed = np.flatnonzero(bed)
    p = np.asarray(xyz[idx_bed], np.float64)
    out = np.zeros(len(p), bool)
    for lo in range(0, len(p), 100_000):
        c = p[lo : lo + 100_000]
        nb, valid = knn_neighbourhoods(p, c, sc.radius, sc.max_neighbours)
        lam = np.linalg.eigvalsh(padded_covariance(p, nb, valid))
        change = lam[:, 0] / np.maximum(lam.sum(axis=1), 1e-12)
        hit = (change >= sc.lambda3) & (valid.sum(axis=1) >= 4)
        zn = np.where(valid[hit], p[nb[hit], 2], np.nan)
        hp = np.nanpercentile(zn, sc.percentile, axis=1)
        above = valid[hit] & (zn > hp[:, None])
        out[nb[hit][above]] = True
    return idx_bed[out]


def ransac_lines(p: np.ndarray, sc: SeedConfig, rng: np.random.Generator) -> list[np.ndarray]:
    """Inlier index sets of 3D lines, extracted one by one."""
    left, lines = np.arange(len(p)), []
    for _ in range(sc.max_lines):
        if len(left) < sc.min_line_points:
            break
        q = p[left]
        ij = rng.integers(0, len(q), (sc.ransac_iters, 2))
        a, d = q[ij[:, 0]], q[ij[:, 1]] - q[ij[:, 0]]
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
        sub = q[rng.choice(len(q), min(len(q), 4000), replace=False)]
        best, best_n = 0, -1
        for h in range(sc.ransac_iters):
            r = sub - a[h]
            n_in = (np.linalg.norm(r - np.outer(r @ d[h], d[h]), axis=1) < sc.inlier).sum()
            if n_in > best_n:
                best, best_n = h, n_in
        r = q - a[best]
        inl = np.linalg.norm(r - np.outer(r @ d[best], d[best]), axis=1) < sc.inlier
        if inl.sum() < sc.min_line_points:
            break
        lines.append(left[inl])
        left = left[~inl]
    return lines


def x_axis_frame(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centre, 2x2 rotation) that fits the points' major axis to x (the seed's alignment)."""
    centre = xy.mean(axis=0)
    _, vec = np.linalg.eigh(np.cov((xy - centre).T))
    rot = vec[:, ::-1]
    return centre, rot * np.sign(np.linalg.det(rot))  # a rotation, never a mirror


def seed_rails(
    xyz: np.ndarray, bed: np.ndarray, sc: SeedConfig, seed: int, gauge: float
) -> np.ndarray:
    """Rail mask: inliers of RANSAC lines whose mean y differ by ``gauge`` ± tol (x-axis frame).

    The candidates are rotated into the frame whose x is the bed's major axis, the lines found
    and paired there; the labels go back by point index (rotating back is the identity on them).
    """
    mask = np.zeros(len(xyz), bool)
    cand = rail_candidates_seed(xyz, bed, sc)
    if len(cand) < sc.min_line_points:
        return mask
    centre, rot = x_axis_frame(np.asarray(xyz[bed, :2], np.float64))
    p = np.asarray(xyz[cand], np.float64)
    p[:, :2] = (p[:, :2] - centre) @ rot
    lines = ransac_lines(p, sc, np.random.default_rng(seed))
    ys = [float(p[ln, 1].mean()) for ln in lines]
    for i in range(len(lines)):
        for j in range(len(lines)):
            if i != j and abs(abs(ys[i] - ys[j]) - gauge) < sc.gauge_tol:
                mask[cand[lines[i]]] = True
    return mask


def seed_contact(xyz: np.ndarray, band: np.ndarray, sc: SeedConfig) -> np.ndarray:
    """Contact mask: DBSCAN clusters of the band that fit a parabola along their direction."""
    from sklearn.cluster import DBSCAN

    mask = np.zeros(len(xyz), bool)
    idx = np.flatnonzero(band)
    if len(idx) < sc.min_wire_points:
        return mask
    p = np.asarray(xyz[idx], np.float64)
    lab = DBSCAN(eps=sc.dbscan_eps, min_samples=sc.dbscan_min).fit_predict(p)
    for k in np.unique(lab[lab >= 0]):
        m = lab == k
        if m.sum() < sc.min_wire_points:
            continue
        q = p[m] - p[m].mean(axis=0)
        _, vec = np.linalg.eigh(np.cov(q[:, :2].T))
        s = q[:, :2] @ vec[:, -1]
        coef = np.polyfit(s, q[:, 2], 2)
        rms = np.sqrt(np.mean((np.polyval(coef, s) - q[:, 2]) ** 2))
        if rms < sc.parabola_rms and np.ptp(s) > 10.0:
            mask[idx[m]] = True
    return mask


def classify_seed(
    xyz: np.ndarray,
    classification: np.ndarray,
    sc: SeedConfig,
    gauge: float,
    seed: int,
    corridor: Sequence[np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Seed 000's labels (rail, contact wire) and flat-confidence probabilities.

    ``gauge``: the track gauge of the rail pairing (m, ``classical.rails.gauge``); ``seed``:
    the RANSAC seed (``classical.seed``). ``corridor``: track axis polylines ((M, 2|3) local
    coordinates) that a person (or an evaluation holding the truth) supplies; the seed then
    runs on the points within ``sc.corridor_crop_m`` of them, as the paper's hand crop, and
    every point outside is "other". Without it the seed runs on the whole tile.
    """
    xyz = np.asarray(xyz)
    keep = None if corridor is None else corridor_crop(xyz[:, :2], corridor, sc.corridor_crop_m)
    bed, contact, _ = coarse_seed(xyz, classification, sc, keep)
    indices = np.zeros(len(xyz), np.uint8)
    indices[seed_rails(xyz, bed, sc, seed, gauge)] = classes.RAIL
    indices[seed_contact(xyz, contact, sc) & (indices == 0)] = classes.CONTACT_WIRE
    return indices, to_probs(indices, np.full(len(xyz), CONFIDENCE, np.float32))
