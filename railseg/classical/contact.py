"""Contact wire of one track: a 1D DBSCAN along the track plus a curve check.

Seed 000 clusters the contact band with DBSCAN and keeps clusters whose curve matches a
parabola. Here the band comes from the data (:func:`~railseg.classical.wires.contact_band`), the
clustering is a 1D DBSCAN along the track (eps = ``max_gap``, which ALS gaps need), and the
curve check accepts a near-horizontal line with slight sag and a zig-zag stagger: height and
lateral offset must stay within a tolerance of their robust local trends.
"""

from __future__ import annotations

import numpy as np

from railseg.classical.wire_config import ContactConfig
from railseg.features import binned_trend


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
