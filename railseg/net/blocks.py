"""Inference blocks: occupied squares of a point set, each grown by an overlap on every side.

:func:`block_index` gives every block's point indices at once (one sort, no loop over
blocks), so a cloud spread over 100 km with a point every few blocks costs what its points
cost, not what its area would. Blocks follow the row-major order of their squares; the indices
of each block are sorted.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Blocks:
    """Point indices of each block: block ``b`` is ``index[starts[b]:starts[b + 1]]``."""

    index: np.ndarray  # (M,) int64, every block's sorted point indices one after another
    starts: np.ndarray  # (B + 1,) int64

    def __len__(self) -> int:
        return len(self.starts) - 1

    @property
    def sizes(self) -> np.ndarray:
        """(B,) points per block."""
        return np.diff(self.starts)

    def __getitem__(self, b: int) -> np.ndarray:
        return self.index[self.starts[b] : self.starts[b + 1]]

    def gather(self, chosen: np.ndarray) -> np.ndarray:
        """The point indices of the blocks ``chosen`` (in that order), one after another."""
        lo, sizes = self.starts[chosen], self.sizes[chosen]
        pos = np.repeat(lo - np.cumsum(sizes) + sizes, sizes) + np.arange(int(sizes.sum()))
        return self.index[pos]


def packs(
    blocks: Blocks, chosen: np.ndarray, points: int
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Point indices and block sizes of each pack of the blocks ``chosen`` (in order), about
    ``points`` points a pack."""
    if not len(chosen):
        return
    sizes = blocks.sizes[chosen]
    pack = (np.cumsum(sizes) - 1) // points
    cuts = np.flatnonzero(np.diff(pack)) + 1
    for part in np.split(np.arange(len(chosen)), cuts):
        yield blocks.gather(chosen[part]), sizes[part]


#: Points handled at a time while the blocks are found (bounds the temporary arrays).
CHUNK = 1 << 20


def block_index(xyz: np.ndarray, block: float, overlap: float, shift: float = 0.0) -> Blocks:
    """The :class:`Blocks` of ``xyz``: occupied ``block`` squares grown by ``overlap``.

    One block of every point when everything fits in a grown square. A point lies in the
    block of its own square and in each occupied neighbour whose grown square holds it. The
    squares' grid starts ``shift`` metres below the points' least x and least y.
    """
    x, y = (np.asarray(xyz[:, k], np.float64) for k in range(2))
    n = len(x)
    lo = np.array([x.min() - shift, y.min() - shift])
    if x.max() - lo[0] <= block + 2 * overlap and y.max() - lo[1] <= block + 2 * overlap:
        return Blocks(np.arange(n), np.array([0, n]))
    # memory: int32 cells and int8 sides per point; each neighbour's candidates by mask
    i = np.floor((x - lo[0]) / block).astype(np.int32)
    j = np.floor((y - lo[1]) / block).astype(np.int32)
    ny = int(j.max()) + 3
    cell = (i.astype(np.int64) + 1) * ny + (j + 1)
    keys = np.unique(cell)
    # a point can reach the grown square of a neighbour only within ``overlap`` of its side
    near = overlap + 1e-9 * block
    side_x = _side(x - (lo[0] + i * block), block, near)
    side_y = _side(y - (lo[1] + j * block), block, near)
    del i, j
    pairs = []  # (block rank) * n + point, a chunk of points at a time (bounded memory)
    for c0 in range(0, n, CHUNK):
        c1 = min(n, c0 + CHUNK)
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                mask = np.ones(c1 - c0, bool)
                if di:
                    mask &= side_x[c0:c1] == di
                if dj:
                    mask &= side_y[c0:c1] == dj
                pts = np.flatnonzero(mask) + c0
                if not len(pts):
                    continue
                want = cell[pts] + di * ny + dj
                if di or dj:
                    k = np.minimum(np.searchsorted(keys, want), len(keys) - 1)
                    occupied = keys[k] == want
                    pts, want = pts[occupied], want[occupied]
                ci, cj = want // ny, want % ny
                x0 = lo[0] + (ci - 1) * block - overlap
                y0 = lo[1] + (cj - 1) * block - overlap
                px, py = x[pts], y[pts]
                inside = (px >= x0) & (px < x0 + block + 2 * overlap)
                inside &= (py >= y0) & (py < y0 + block + 2 * overlap)
                rank = np.searchsorted(keys, want[inside])
                pairs.append(rank * np.int64(n) + pts[inside])
    del cell, side_x, side_y, x, y
    pair = np.concatenate(pairs)
    del pairs
    pair.sort()
    b = pair // n
    first = np.flatnonzero(np.r_[True, b[1:] != b[:-1]])
    del b
    pair %= n
    return Blocks(pair, np.append(first, len(pair)).astype(np.int64))


def _side(frac: np.ndarray, block: float, near: float) -> np.ndarray:
    """(N,) int8: -1 within ``near`` of a square's low side, 1 of its high side, else 0."""
    out = np.zeros(len(frac), np.int8)
    out[frac >= block - near] = 1
    out[frac < near] = -1  # the low side first, as the rule reads
    return out
