"""Follow a track from a seed: piecewise quadratic fits of both rails, step by step.

Works on rail-head candidate points in local coordinates. Each step fits the lateral offset
of the two rails (known span) as a quadratic of the along-track distance over a window
ahead, so curves and grades are followed without rotating anything to an axis.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from railseg.classical.rails_config import RailsConfig


def _lstsq(a: np.ndarray, y: np.ndarray, deg: int) -> np.ndarray:
    cols = [np.ones_like(a), a, a * a][: deg + 1]
    coef, *_ = np.linalg.lstsq(np.stack(cols, 1), y, rcond=None)
    return np.concatenate([coef, np.zeros(3 - len(coef))])


def _fit_window(
    a: np.ndarray,
    lat: np.ndarray,
    side: np.ndarray,
    z: np.ndarray,
    half: float,
    pred: np.ndarray,
    cfg: RailsConfig,
) -> tuple[np.ndarray, list[np.ndarray], int] | None:
    """Lateral quadratic and per-rail z lines from gated points, or None without support."""
    res = lat - side * half
    gate = np.abs(res - pred) < cfg.search_tol
    coef = None
    for tol in (cfg.search_tol, 2 * cfg.fit_tol, cfg.fit_tol):
        left, right = gate & (side > 0), gate & (side < 0)
        if left.sum() < 2 or right.sum() < 2 or gate.sum() < 2 * cfg.min_support:
            return None
        deg = 2 if np.ptp(a[gate]) > 0.5 * cfg.window else 1
        coef = _lstsq(a[gate], res[gate], deg)
        coef[2] = np.clip(coef[2], -1 / 500.0, 1 / 500.0)
        fit = coef[0] + coef[1] * a + coef[2] * a * a
        gate = np.abs(res - fit) < tol
    off = np.abs(res - fit)
    off = (off > 3 * cfg.fit_tol) & (off < 3 * cfg.search_tol)
    width_ratio = (3 * cfg.search_tol - 3 * cfg.fit_tol) / cfg.fit_tol
    for sd in (1.0, -1.0):  # each rail a line denser than its surroundings, not rough ground
        if (gate & (side == sd)).sum() * width_ratio < cfg.min_contrast * max(
            (off & (side == sd)).sum(), 1
        ):
            return None
    zs = []
    for s in (1.0, -1.0):
        m = gate & (side == s)
        if m.sum() < 2:
            return None
        zc = _lstsq(a[m], z[m], 1 if np.ptp(a[m]) > 2.0 else 0)
        top = z[m] - (zc[0] + zc[1] * a[m])
        zc[0] += np.percentile(top, 75)  # head tops, not the web
        zs.append(zc)
    if abs(zs[0][0] - zs[1][0]) > cfg.max_cant:
        return None  # one "rail" is a ballast or platform edge, not a rail head
    return coef, zs, int(gate.sum())


def follow(
    tree: cKDTree,
    pts: np.ndarray,
    centre: np.ndarray,
    direction: np.ndarray,
    cfg: RailsConfig,
    bounds: tuple[np.ndarray, np.ndarray],
    stop: cKDTree | None = None,
) -> np.ndarray:
    """Walk from ``centre`` along ``direction``; rows (x, y, z_plus, z_minus, support).

    ``z_plus`` is the rail on the left of ``direction``. Stops outside ``bounds``, after
    ``max_gap`` m without support, or on reaching an axis already in ``stop``.
    """
    half = cfg.half_span
    c, t = np.asarray(centre, float), np.asarray(direction, float) / np.linalg.norm(direction)
    curv, zp, zm, gap, rows = 0.0, np.nan, np.nan, 0.0, []
    rad = np.hypot(0.5 * cfg.window + 1.0, half + 0.5)
    for _ in range(int(4000 / cfg.step)):
        if np.any(c < bounds[0] - 1.0) or np.any(c > bounds[1] + 1.0):
            break
        if stop is not None and rows and stop.query(c)[0] < cfg.min_spacing - 0.5:
            break
        n = np.array([-t[1], t[0]])
        idx = tree.query_ball_point(c + 0.5 * cfg.window * t, rad)
        p = pts[idx]
        d = p[:, :2] - c
        a, lat = d @ t, d @ n
        keep = (a > -1.0) & (a < cfg.window) & (np.abs(np.abs(lat) - half) < 3 * cfg.search_tol)
        a, lat, z = a[keep], lat[keep], p[keep, 2]
        pred = 0.5 * curv * a * a
        got = _fit_window(a, lat, np.sign(lat), z, half, pred, cfg) if len(a) else None
        if got is None:
            gap += cfg.step
            if gap > cfg.max_gap or not rows:  # no coasting before the first support
                break
            rows.append((*c, zp, zm, 0.0))
            c = c + cfg.step * t + 0.5 * curv * cfg.step**2 * n
            continue
        coef, (cp, cm), support = got
        gap = 0.0
        zp, zm = cp[0], cm[0]
        rows.append((*(c + coef[0] * n), zp, zm, float(support)))
        s = cfg.step
        c = c + s * t + (coef[0] + coef[1] * s + coef[2] * s * s) * n
        t = t + (coef[1] + 2 * coef[2] * s) * n
        t /= np.linalg.norm(t)
        curv = 0.5 * curv + coef[2]  # smoothed 2 * b2
        zp, zm = cp[0] + cp[1] * s, cm[0] + cm[1] * s
    out = np.array(rows, dtype=float).reshape(-1, 5)
    supported = np.flatnonzero(out[:, 4] > 0)
    return out[: supported[-1] + 1] if len(supported) else out[:0]


def follow_both(
    tree: cKDTree,
    pts: np.ndarray,
    centre: np.ndarray,
    direction: np.ndarray,
    cfg: RailsConfig,
    bounds: tuple[np.ndarray, np.ndarray],
    stop: cKDTree | None = None,
) -> np.ndarray:
    """Follow both ways from a seed; rows ordered along ``direction``."""
    fwd = follow(tree, pts, centre, direction, cfg, bounds, stop)
    bwd = follow(tree, pts, centre, -np.asarray(direction, float), cfg, bounds, stop)
    bwd = bwd[::-1][:, [0, 1, 3, 2, 4]]  # the left rail of -direction is the right one
    if len(bwd) and len(fwd):
        bwd = bwd[:-1]
    return np.concatenate([bwd, fwd])
