"""Poles in train-LiDAR scans (sensor frame): vertical linear clusters standing on the ground.

Used to make pseudo-labels for the localization network and pole landmarks for the filter.
The local ground is the lowest point near each ``ground_cell`` cell; points at ``shaft``
heights above it fill a ``cell`` column grid (so crossbars and heads do not widen a pole).
Connected columns with a small footprint that start near the ground and rise ``min_height`` m
are poles, unless points above the shaft spread around them (a tree crown). Poles taller than
``mast_height`` are called masts.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import Field
from scipy import ndimage

from railseg.classes import MAST, OTHER
from railseg.section import Section


class PoleConfig(Section):
    cell: float = Field(0.4, gt=0, description="column grid cell in the sensor frame (m)")
    min_height: float = Field(2.5, gt=0, description="min vertical extent of a pole (m)")
    max_footprint: float = Field(1.3, gt=0, description="max horizontal extent of a pole (m)")
    min_points: int = Field(8, ge=1, description="min points per pole")
    max_range: float = Field(80.0, gt=0, description="max sensor range searched (m)")
    ground_cell: float = Field(1.0, gt=0, description="cell of the local ground estimate (m)")
    shaft: tuple[float, float] = Field((1.0, 3.5), description="heights of the shaft part (m)")
    min_lateral: float = Field(1.5, ge=0, description="min |y| in the sensor frame (m)")
    canopy_reach: float = Field(1.2, gt=0, description="ring searched for a tree crown (m)")
    max_canopy_cells: int = Field(10, ge=1, description="crown cells in the ring: a tree")
    mast_height: float = Field(6.0, gt=0, description="poles taller than this are masts (m)")


@dataclass
class Poles:
    """Per-point pseudo-labels and one row per pole instance."""

    labels: np.ndarray  # uint8 (N,) training indices: MAST on pole points, OTHER elsewhere
    instance: np.ndarray  # uint32 (N,), 1..K, 0 = none
    confidence: np.ndarray  # float32 (N,)
    xy: np.ndarray  # float64 (K, 2) foot position in the sensor frame
    height: np.ndarray  # float64 (K,) top above the local ground (m)
    is_mast: np.ndarray  # bool (K,), taller than ``mast_height``
    score: np.ndarray  # float32 (K,) instance confidence


def read_scan(path: Path | str) -> np.ndarray:
    """A SemanticKITTI ``velodyne/*.bin`` scan as float32 (N, 4): x, y, z, intensity."""
    return np.fromfile(path, dtype=np.float32).reshape(-1, 4)


def _grid(xy: np.ndarray, lo: np.ndarray, cell: float, shape: tuple) -> tuple[np.ndarray, ...]:
    ij = np.floor((xy - lo) / cell).astype(np.int64)
    return np.clip(ij[:, 0], 0, shape[0] - 1), np.clip(ij[:, 1], 0, shape[1] - 1)


def detect_poles(points: np.ndarray, cfg: PoleConfig | None = None) -> Poles:
    """Poles in one scan, ``points`` (N, >=3) in the sensor frame (x forward, y left, z up)."""
    cfg = cfg or PoleConfig()
    n = len(points)
    labels, inst = np.full(n, OTHER, np.uint8), np.zeros(n, np.uint32)
    conf = np.zeros(n, np.float32)
    empty = Poles(
        labels,
        inst,
        conf,
        np.zeros((0, 2)),
        np.zeros(0),
        np.zeros(0, bool),
        np.zeros(0, np.float32),
    )
    xyz = np.asarray(points[:, :3], np.float64)
    use = np.flatnonzero(np.hypot(xyz[:, 0], xyz[:, 1]) < cfg.max_range)
    if len(use) < cfg.min_points:
        return empty
    p = xyz[use]
    lo = p[:, :2].min(0)
    gshape = tuple(((p[:, :2].max(0) - lo) / cfg.ground_cell).astype(int) + 1)
    gi, gj = _grid(p[:, :2], lo, cfg.ground_cell, gshape)
    gz = np.full(gshape, np.inf)
    np.minimum.at(gz, (gi, gj), p[:, 2])
    gz = ndimage.minimum_filter(gz, size=3)  # a pole cell may hold no ground return
    hg = p[:, 2] - gz[gi, gj]
    shape = tuple(((p[:, :2].max(0) - lo) / cfg.cell).astype(int) + 1)
    ci, cj = _grid(p[:, :2], lo, cfg.cell, shape)
    shaft = (hg > cfg.shaft[0]) & (hg < cfg.shaft[1]) & (np.abs(p[:, 1]) >= cfg.min_lateral)
    occ = np.zeros(shape, bool)
    occ[ci[shaft], cj[shaft]] = True
    comp, k = ndimage.label(occ, structure=np.ones((3, 3)))
    if k == 0:
        return empty
    lab = comp[ci, cj] - 1
    lab[hg <= 0.15] = -1
    on = lab >= 0
    lo_h, hi_h = np.full(k, np.inf), np.full(k, -np.inf)
    np.minimum.at(lo_h, lab[on], hg[on])
    np.maximum.at(hi_h, lab[on], hg[on])
    cnt = np.bincount(lab[on], minlength=k)
    sl = ndimage.find_objects(comp)
    foot = np.array([max(s[0].stop - s[0].start, s[1].stop - s[1].start) for s in sl]) * cfg.cell
    good = (
        (foot <= cfg.max_footprint) & (hi_h - lo_h >= cfg.min_height) & (lo_h < cfg.shaft[0] + 0.8)
    )
    good &= cnt >= cfg.min_points
    upper = np.zeros(shape, bool)  # points above the shaft: a canopy spreads, a pole does not
    up = hg > cfg.shaft[1]
    upper[ci[up], cj[up]] = True
    r = int(np.ceil(cfg.canopy_reach / cfg.cell))
    for c in np.flatnonzero(good):
        box = tuple(slice(max(s.start - r, 0), s.stop + r) for s in sl[c])
        good[c] = (upper[box] & (comp[box] != c + 1)).sum() < cfg.max_canopy_cells
    ids = np.flatnonzero(good)
    new = np.zeros(k, np.int64)
    new[ids] = np.arange(1, len(ids) + 1)
    pid = np.where(on, new[np.maximum(lab, 0)], 0)
    keep = pid > 0
    score = np.clip(cnt[ids] / (4.0 * cfg.min_points), 0.3, 1.0).astype(np.float32)
    labels[use[keep]] = MAST
    inst[use[keep]] = pid[keep]
    conf[use[keep]] = score[pid[keep] - 1]
    xy = np.zeros((len(ids), 2))
    for q in range(2):
        xy[:, q] = np.bincount(pid[keep] - 1, p[keep, q], len(ids)) / cnt[ids]
    height = hi_h[ids]
    return Poles(labels, inst, conf, xy, height, height >= cfg.mast_height, score)
