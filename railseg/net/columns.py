"""One label per mast: the ALS network's half-found masts completed up their column.

A mast is one rigid vertical object, but the network labels its points one by one, and on
surveys unlike its training data it may call a mast's upper half mast and its lower half
other (docs/network.md, "Masts found in part"). This pass groups the points the network
gives some mast probability (``seed_probability``) into columns in plan (touching cells of
``seed_gap``, :func:`railseg.features.cell_components`), takes each column's
points between its foot (the ``foot_quantile`` of a ring around it, plus ``foot_margin``) and
``below_top`` m under its highest seed, and where their mean mast probability reaches
``vote`` labels the column's "other" points of at least ``min_probability`` mast. Only
"other" points change: rails and wires keep the network's labels, and the probabilities are
left as the network gave them.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field
from scipy.spatial import cKDTree

from railseg.classes import MAST, OTHER
from railseg.features import cell_components
from railseg.section import Section

#: Cell keys (i * KEY + j) and the 3 x 3 cell steps around a seed's cell.
KEY = 1 << 31
STEPS = np.array([(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1)], np.int64)


class MastColumnConfig(Section):
    enabled: bool = Field(True, description="complete the network's masts up their column")
    seed_probability: float = Field(
        0.5, ge=0, le=1, description="points of this mast probability start a column"
    )
    min_seeds: int = Field(5, ge=1, description="seed points a column needs")
    seed_gap: float = Field(0.6, gt=0, description="seeds in touching cells of this join (m)")
    max_radius: float = Field(0.8, gt=0, description="largest column radius in plan (m)")
    min_radius: float = Field(0.25, gt=0, description="smallest column radius in plan (m)")
    pad: float = Field(0.3, ge=0, description="added to the seeds' radius (m)")
    ring: float = Field(2.5, gt=0, description="width of the ring that gives the foot (m)")
    foot_quantile: float = Field(0.5, ge=0, le=1, description="ring quantile = column foot")
    foot_margin: float = Field(0.3, ge=0, description="labelled from this above the foot (m)")
    below_top: float = Field(0.5, ge=0, description="labelled up to this under the top seed (m)")
    vote: float = Field(0.25, ge=0, le=1, description="mean mast probability a column needs")
    min_probability: float = Field(
        0.02, ge=0, le=1, description="a column's points below this mast probability stay"
    )


def complete_masts(
    xyz: np.ndarray, probs: np.ndarray, labels: np.ndarray, cfg: MastColumnConfig
) -> np.ndarray:
    """``labels`` with the "other" points of voted mast columns labelled mast (a copy)."""
    out = labels.copy()
    if not cfg.enabled:
        return out
    free = (labels == OTHER) | (labels == MAST)
    seeds = np.flatnonzero(free & (probs[:, MAST] >= cfg.seed_probability))
    if len(seeds) < cfg.min_seeds:
        return out
    # seeds in touching seed_gap cells form one column (linear in the seeds)
    ij = np.floor((xyz[seeds, :2] - xyz[seeds, :2].min(axis=0)) / cfg.seed_gap).astype(np.int64)
    group = cell_components(ij[:, 0], ij[:, 1])
    # the points within reach of a seed (cells of the reach, a seed's and the eight around)
    reach = cfg.max_radius + cfg.pad + cfg.ring
    cell = np.floor(xyz[:, :2] / reach).astype(np.int64)
    key = cell[:, 0] * KEY + cell[:, 1]
    around = (cell[seeds, None, :] + STEPS[None]).reshape(-1, 2)
    near_seed = np.flatnonzero(np.isin(key, np.unique(around[:, 0] * KEY + around[:, 1])))
    tree = cKDTree(xyz[near_seed, :2])
    order = np.argsort(group, kind="stable")
    for s in np.split(seeds[order], np.cumsum(np.bincount(group))[:-1]):
        if len(s) < cfg.min_seeds:
            continue
        centre = np.median(xyz[s, :2], axis=0)
        spread = np.percentile(np.linalg.norm(xyz[s, :2] - centre, axis=1), 95)
        radius = float(np.clip(spread, cfg.min_radius, cfg.max_radius)) + cfg.pad
        near = near_seed[np.asarray(tree.query_ball_point(centre, radius + cfg.ring), np.int64)]
        dist = np.linalg.norm(xyz[near, :2] - centre, axis=1)
        ring = near[dist > radius + 0.5]
        if len(ring) < 3:
            continue
        foot = np.quantile(xyz[ring, 2], cfg.foot_quantile) + cfg.foot_margin
        top = xyz[s, 2].max() - cfg.below_top
        col = near[dist <= radius]
        z = xyz[col, 2]
        col = col[(z > foot) & (z < top) & free[col]]
        if len(col) and probs[col, MAST].mean() >= cfg.vote:
            flip = col[(labels[col] == OTHER) & (probs[col, MAST] >= cfg.min_probability)]
            out[flip] = MAST
    return out
