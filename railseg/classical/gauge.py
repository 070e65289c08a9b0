"""Track gauge: measured on each fitted track, and a warning when it is not the setting."""

from __future__ import annotations

import warnings

import numpy as np
from scipy.spatial import cKDTree

from railseg.classical.rails_config import RailsConfig
from railseg.classical.tracks import Track


def measure_gauge(track: Track, pts: np.ndarray, tree: cKDTree, cfg: RailsConfig) -> float:
    """Median inner-face gauge (m) of a fitted track over its 10 m sections; NaN if unknown.

    Per section: the distance between the two rail lines minus the head width, plus how far
    each rail's head points (within ``search_tol``) lie outside its line, so a gauge the
    tracker was not set for is measured too.
    """
    vert = np.arange(len(track.axis)) // 10
    outward = []
    for line, side in ((track.left, 1.0), (track.right, -1.0)):
        tang = np.gradient(line[:, :2], axis=0)
        tang /= np.maximum(np.linalg.norm(tang, axis=1, keepdims=True), 1e-9)
        near = tree.query_ball_point(line[:, :2], 0.5)
        idx = np.unique(np.concatenate([np.asarray(i, dtype=np.int64) for i in near]))
        med = np.full(vert[-1] + 1, np.nan)
        if len(idx):
            _, j = cKDTree(line[:, :2]).query(pts[idx, :2])
            rel = pts[idx] - line[j]
            out = side * (tang[j, 0] * rel[:, 1] - tang[j, 1] * rel[:, 0])
            ok = (np.abs(out) < cfg.search_tol) & (np.abs(rel[:, 2]) < 0.06)
            for k in np.unique(vert[j[ok]]):
                sel = out[ok][vert[j[ok]] == k]
                med[k] = np.median(sel) if len(sel) >= 3 else np.nan
        outward.append(med)
    width = np.linalg.norm(track.left[:, :2] - track.right[:, :2], axis=1)
    width = np.bincount(vert, width) / np.bincount(vert)
    gauge = width - cfg.head_width + outward[0] + outward[1]
    return float(np.nanmedian(gauge)) if np.isfinite(gauge).any() else float("nan")


def check_gauge(tracks: list[Track], cfg: RailsConfig) -> None:
    """Warn when the measured gauge is off the setting by > ``gauge_warn`` on most track."""
    total = sum(t.length for t in tracks)
    off = [t for t in tracks if abs(t.gauge - cfg.gauge) > cfg.gauge_warn]
    if total >= max(cfg.gauge_warn_length, 1e-9) and sum(t.length for t in off) > 0.5 * total:
        measured = float(np.median([t.gauge for t in off]))
        warnings.warn(
            f"measured track gauge {measured:.3f} m differs from the setting "
            f"rails.gauge={cfg.gauge:.3f} m on most of the track; set rails.gauge",
            stacklevel=2,
        )
