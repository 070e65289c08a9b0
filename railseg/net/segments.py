"""Several inference blocks in one array: per-block reductions and cells, all at once.

A packed input holds the points of many small blocks one block after another, each in its
own crop frame. :class:`Segments` computes, for every block at once, what
:mod:`railseg.net.inputs` and :mod:`railseg.net.voxels` compute for one block alone: bounds,
medians, grid cells and height quantiles keyed by (block, cell), so no cell or voxel is
shared between two blocks. Each reproduces the one-block arithmetic (the same origins, the
same millimetre ranking of heights), so a block gives the same features packed or alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Segments:
    """Contiguous runs of points, one per block: run ``g`` starts at ``starts[g]``."""

    starts: np.ndarray  # (G,) int64
    gid: np.ndarray  # (N,) int64, the run of every point

    @classmethod
    def of_sizes(cls, sizes: np.ndarray) -> Segments:
        """Runs of the given (positive) sizes, in order."""
        sizes = np.asarray(sizes, np.int64)
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        return cls(starts, np.repeat(np.arange(len(sizes), dtype=np.int64), sizes))

    def __len__(self) -> int:
        return len(self.starts)

    def min(self, v: np.ndarray) -> np.ndarray:
        """(G,) minimum of ``v`` per run."""
        return np.minimum.reduceat(v, self.starts)

    def max(self, v: np.ndarray) -> np.ndarray:
        """(G,) maximum of ``v`` per run."""
        return np.maximum.reduceat(v, self.starts)

    def median(self, v: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """(G,) median of ``v`` (of its ``mask`` elements) per run (:func:`group_median`)."""
        return group_median(self.gid, v, len(self), mask)

    def cells(self, xy: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray, int]:
        """Cell id per point of (block, xy cell), sorted unique flat keys, and the key step of
        one cell in x (one in y is 1).

        Cells start at each block's lower corner on a multiple of ``cell``, as
        :func:`railseg.features.occupied_cells` places them for the block alone; every key
        has a free cell on each side, so a neighbour key never lands in another block.
        """
        ij = []
        for k in range(2):
            lo = np.floor(self.min(xy[:, k]) / cell) * cell
            ij.append(np.floor((xy[:, k] - lo[self.gid]) / cell).astype(np.int64))
        h, w = int(ij[0].max()) + 3, int(ij[1].max()) + 3
        flat = (self.gid * h + ij[0] + 1) * w + ij[1] + 1
        keys, ids = np.unique(flat, return_inverse=True)
        return ids.ravel(), keys, w

    def quantiles(self, ids: np.ndarray, values: np.ndarray, qs: list[float]) -> np.ndarray:
        """(C, len(qs)) quantiles of ``values`` per cell id (cells of one run each).

        As :func:`railseg.features.group_quantiles` ranks them for one block: by cell, then
        by millimetres above the block's lowest value, then by index; the q-quantile is the
        element at floor(q * (count - 1)).
        """
        v = np.asarray(values, np.float64)
        vq = np.round((v - self.min(v)[self.gid]) * 1000.0).astype(np.int64)
        np.minimum(vq, (1 << 32) - 1, out=vq)
        order = np.lexsort((vq, ids))
        counts = np.bincount(ids)
        first = np.concatenate([[0], np.cumsum(counts)[:-1]])
        values = np.asarray(values)
        out = np.empty((len(counts), len(qs)))
        for k, q in enumerate(qs):
            out[:, k] = values[order[first + np.floor(q * (counts - 1)).astype(np.int64)]]
        return out

    def voxels(self, coords: np.ndarray) -> np.ndarray:
        """Compact id per point of (block, integer (N, 3) voxel coordinates)."""
        rel = [coords[:, k] - self.min(coords[:, k])[self.gid] for k in range(3)]
        flat = self.gid
        for r in rel:
            flat = flat * (int(r.max()) + 1) + r
        return np.unique(flat, return_inverse=True)[1].ravel()


def group_median(
    gid: np.ndarray, v: np.ndarray, n_groups: int, mask: np.ndarray | None = None
) -> np.ndarray:
    """(n_groups,) median of ``v`` (of its ``mask`` elements) per group id ``gid`` (any order),
    as ``np.median`` gives it (the mean of the two middle values of an even count; NaN where a
    group has none)."""
    gid = gid if mask is None else gid[mask]
    vals = v if mask is None else v[mask]
    counts = np.bincount(gid, minlength=n_groups)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    s = vals[np.lexsort((vals, gid))]
    out = np.full(n_groups, np.nan, dtype=np.result_type(v.dtype, np.float32))
    has = counts > 0
    half, c0 = counts[has] // 2, first[has]
    upper = s[c0 + half]
    lower = s[c0 + np.maximum(half - 1, 0)]
    even = counts[has] % 2 == 0
    out[has] = np.where(even, (lower + upper) / 2, upper)
    return out
