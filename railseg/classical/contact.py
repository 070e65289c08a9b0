"""Contact wire of one track: a 1D DBSCAN along the track plus a curve check.

Seed 000 clusters the contact band with DBSCAN and keeps clusters whose curve matches a
parabola. Here the band comes from the data (:func:`~railseg.classical.wires.contact_band`), the
clustering is a 1D DBSCAN along the track (eps = ``max_gap``, which ALS gaps need), and the
curve check accepts a near-horizontal line with slight sag and a zig-zag stagger: height and
lateral offset must stay within a tolerance of their robust local trends.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from railseg.features import binned_trend
from railseg.section import Section


class ContactConfig(Section):
    min_height: float = Field(3.5, description="lowest contact wire height above rail top (m)")
    max_height: float = Field(9.0, description="highest contact wire height searched (m)")
    max_lateral: float = Field(1.0, gt=0, description="max |offset| of a wire from its track (m)")
    bin: float = Field(0.05, gt=0, description="height histogram bin (m)")
    s_cell: float = Field(5.0, gt=0, description="along-track cell counted for band coverage (m)")
    min_coverage: int = Field(5, ge=1, description="s-cells a band must cover to be a wire")
    band_tol: float = Field(0.12, gt=0, description="half width of the contact band (m)")
    max_gap: float = Field(12.0, gt=0, description="1D DBSCAN eps along the track (m)")
    min_points: int = Field(6, ge=1, description="min points of a contact cluster")
    min_length: float = Field(8.0, gt=0, description="min along-track length of a cluster (m)")
    window: float = Field(4.0, gt=0, description="along-track bin of the curve check (m)")
    height_tol: float = Field(0.08, gt=0, description="max height residual of the curve (m)")
    lateral_tol: float = Field(0.2, gt=0, description="max lateral residual (zig-zag) (m)")


def runs_along(s: np.ndarray, eps: float) -> np.ndarray:
    """Cluster id per point of a 1D DBSCAN (min_samples 1) on ``s`` with radius ``eps``."""
    order = np.argsort(s, kind="stable")
    lab = np.empty(len(s), np.int64)
    lab[order] = np.cumsum(np.r_[0, np.diff(s[order]) > eps])
    return lab


def detect_contact(
    s: np.ndarray, d: np.ndarray, h: np.ndarray, hc: float, cfg: ContactConfig
) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Indices of contact wire points, their confidence and the wire's lateral line.

    ``s, d, h`` are one track's candidates (along, lateral, height above rail top) and ``hc``
    the estimated contact height. The lateral line ``(s_knots, d_knots)`` lets the catenary
    stage look straight above the wire.
    """
    band = np.flatnonzero((np.abs(h - hc) <= cfg.band_tol) & (np.abs(d) < cfg.max_lateral))
    keep = np.zeros(0, np.int64)
    res_all = np.zeros(0)
    if len(band) >= cfg.min_points:
        lab = runs_along(s[band], cfg.max_gap)
        for _ in range(2):  # trend, reject outliers, re-estimate on the kept points
            ht = binned_trend(s[band], h[band], cfg.window)
            dt = binned_trend(s[band], d[band], cfg.window)
            rh, rd = np.abs(h[band] - ht), np.abs(d[band] - dt)
            ok = (rh <= cfg.height_tol) & (rd <= cfg.lateral_tol)
            band, lab, rh = band[ok], lab[ok], rh[ok]
            if len(band) < cfg.min_points:
                break
        if len(band):
            ids, inv, cnt = np.unique(lab, return_inverse=True, return_counts=True)
            lo = np.full(len(ids), np.inf)
            hi = np.full(len(ids), -np.inf)
            np.minimum.at(lo, inv, s[band])
            np.maximum.at(hi, inv, s[band])
            good = (cnt >= cfg.min_points) & (hi - lo >= cfg.min_length)
            sel = good[inv]
            keep, res_all = band[sel], rh[sel]
    conf = np.clip(1.0 - 0.5 * res_all / cfg.height_tol, 0.0, 1.0).astype(np.float32)
    if len(keep) >= 2:
        order = np.argsort(s[keep])
        sk = s[keep][order]
        line = (sk, binned_trend(sk, d[keep][order], cfg.window))
    else:
        line = (np.zeros(0), np.zeros(0))
    return keep, conf, line
