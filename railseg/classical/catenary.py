"""Catenary (messenger) wire of one track by region growing above its contact wire.

Seed 000 (section 8.3) proposes region growing from the detected tracks. Seeds are the points
straight above the contact wire, between ``min_above`` and ``max_above`` over it; regions grow
along the track in an anisotropic neighbourhood (``grow_ds`` along, ``grow_dh`` up,
``grow_dl`` across), which follows the parabolic sag between masts but not a jump onto a
portal beam. On sparse ALS the along and up steps widen with the mean seed gap
(:func:`grow_step`), so the few messenger returns of a span still connect.
Points with many neighbours beside the wire at the same height belong to a
cross-track structure (portal beam, bridge) and are no seeds. A region must run along the
track for ``min_length`` m, so feeders and crossing lines, which are never long and straight
above the wire, drop out; the kept points must lie near a robust local sag curve.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from railseg.features import binned_trend
from railseg.section import Section


class CatenaryConfig(Section):
    min_above: float = Field(0.3, description="lowest messenger height above contact (m)")
    max_above: float = Field(2.6, description="highest messenger height above contact (m)")
    lateral_tol: float = Field(0.35, gt=0, description="max |offset| from the contact wire (m)")
    grow_ds: float = Field(3.0, gt=0, description="region growing step along the track (m)")
    grow_dh: float = Field(0.15, gt=0, description="region growing height step (m)")
    grow_dl: float = Field(0.25, gt=0, description="region growing lateral step (m)")
    grow_gaps: float = Field(
        7.0, ge=0, description="min along-track step in mean seed gaps (sparse data; 0: off)"
    )
    max_grow_ds: float = Field(12.0, gt=0, description="cap of the density-scaled step (m)")
    min_points: int = Field(6, ge=1, description="min points of a grown region")
    min_length: float = Field(10.0, gt=0, description="min along-track length of a region (m)")
    window: float = Field(3.0, gt=0, description="along-track bin of the sag check (m)")
    height_tol: float = Field(0.12, gt=0, description="max residual to the local sag curve (m)")
    cross_reach: float = Field(2.5, gt=0, description="lateral reach of the cross-beam test (m)")
    cross_min: int = Field(3, ge=1, description="points off the wire that mark a cross beam")


def _regions(p: np.ndarray) -> np.ndarray:
    """Connected components of points within distance 1 of each other."""
    pairs = cKDTree(p).query_pairs(1.0, output_type="ndarray")
    n = len(p)
    g = coo_matrix((np.ones(len(pairs), np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)[1]


def _cross_beam(s, dd, h, seeds, cfg: CatenaryConfig) -> np.ndarray:
    """True for seeds with at least ``cross_min`` points beside the wire at their s and h."""
    off = np.flatnonzero((np.abs(dd) > 0.6) & (np.abs(dd) < cfg.cross_reach))
    if len(off) == 0 or len(seeds) == 0:
        return np.zeros(len(seeds), bool)
    scale = np.array([1 / 0.4, 1 / 0.25])
    tree = cKDTree(np.column_stack([s[off], h[off]]) * scale)
    q = np.column_stack([s[seeds], h[seeds]]) * scale
    return tree.query_ball_point(q, 1.0, return_length=True) >= cfg.cross_min


def grow_step(s: np.ndarray, cfg: CatenaryConfig) -> float:
    """Along-track region growing step for seeds at ``s``: ``grow_ds`` unless the data is sparse.

    A thin messenger returns few ALS points; their along-track gaps are roughly exponential,
    so a 60 m span at half a point per metre has gaps of 8 m or more that a fixed step cannot
    bridge. The step is therefore at least ``grow_gaps`` mean seed gaps (capped at
    ``max_grow_ds``); at normal density that is below ``grow_ds`` and nothing changes.
    """
    if cfg.grow_gaps <= 0 or len(s) < 2:
        return cfg.grow_ds
    gap = float(np.ptp(s)) / (len(s) - 1)  # mean gap (the median is small: scan-line pairs)
    return float(np.clip(cfg.grow_gaps * gap, cfg.grow_ds, max(cfg.grow_ds, cfg.max_grow_ds)))


def grow_catenary(
    s: np.ndarray,
    d: np.ndarray,
    h: np.ndarray,
    hc: float,
    wire_line: tuple[np.ndarray, np.ndarray],
    cfg: CatenaryConfig,
) -> tuple[np.ndarray, np.ndarray]:
    """Indices of messenger points among one track's candidates and their confidence.

    ``s, d, h`` are (along, lateral, height above rail top); ``hc`` the contact height and
    ``wire_line`` the contact wire's lateral line (s knots, d knots), empty if none was found.
    """
    none = np.zeros(0, np.int64), np.zeros(0, np.float32)
    if len(wire_line[0]) < 2:
        return none
    dd = d - np.interp(s, *wire_line)
    above = h - hc
    seeds = np.flatnonzero(
        (above >= cfg.min_above) & (above <= cfg.max_above) & (np.abs(dd) < cfg.lateral_tol)
    )
    seeds = seeds[~_cross_beam(s, dd, h, seeds, cfg)]
    if len(seeds) < cfg.min_points:
        return none
    ds = grow_step(s[seeds], cfg)
    dh = cfg.grow_dh * ds / cfg.grow_ds  # the same slope allowance along the sag
    p = np.column_stack([s[seeds] / ds, h[seeds] / dh, dd[seeds] / cfg.grow_dl])
    lab = _regions(p)
    cnt = np.bincount(lab)
    lo = np.full(len(cnt), np.inf)
    hi = np.full(len(cnt), -np.inf)
    np.minimum.at(lo, lab, s[seeds])
    np.maximum.at(hi, lab, s[seeds])
    good = (cnt >= cfg.min_points) & (hi - lo >= cfg.min_length)
    keep = seeds[good[lab]]
    res = np.zeros(len(keep))
    for _ in range(2):  # the sag curve: robust local trend, outliers out, once more
        if len(keep) < cfg.min_points:
            return none
        res = np.abs(h[keep] - binned_trend(s[keep], h[keep], cfg.window))
        ok = res <= cfg.height_tol
        keep, res = keep[ok], res[ok]
    conf = np.clip(1.0 - 0.5 * res / cfg.height_tol, 0.0, 1.0).astype(np.float32)
    return keep, conf
