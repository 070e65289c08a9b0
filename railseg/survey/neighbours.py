"""Tile footprints from their headers, the tiles near each other, and duplicates: the one
neighbour and duplicate search, used by the catalogue (:mod:`.catalog`) and by buffered runs
(:mod:`.batch`).

:class:`FootprintIndex` files each footprint in a uniform grid; :func:`neighbour_table` gives
each tile the others within a buffer (one of a group of duplicates at most, never its own);
:func:`duplicate_pairs` and :func:`duplicate_groups` find tiles that cover the same footprint.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

SAME_AREA_TOL = 0.01  # m: footprints this close are the same area (duplicates)


@dataclass(frozen=True)
class TileInfo:
    """What a tile's header says, and the file's identity (size, modification time)."""

    path: Path
    mins: tuple[float, float, float]
    maxs: tuple[float, float, float]
    points: int
    point_format: int
    crs: str | None  # WKT, or None when the file names no CRS
    epsg: int | None
    size: int
    mtime_ns: int

    def overlaps(self, other: TileInfo, buffer: float = 0.0) -> bool:
        """Whether the footprints, this one grown by ``buffer`` m, intersect (xy)."""
        return all(
            self.mins[k] - buffer <= other.maxs[k] and other.mins[k] <= self.maxs[k] + buffer
            for k in (0, 1)
        )

    def same_area(self, other: TileInfo, tol: float = SAME_AREA_TOL) -> bool:
        """Whether two tiles cover the same footprint (within ``tol`` m): a duplicate."""
        return all(
            abs(a - b) <= tol
            for a, b in zip(self.mins + self.maxs, other.mins + other.maxs, strict=True)
        )


class FootprintIndex:
    """A uniform grid over tile footprints (xy) for finding the tiles near a box.

    Cells are one median footprint side wide; each tile is filed in the cells its footprint
    covers, so a query reads a few cells instead of every tile (building O(n), a query O(1) for
    tiles of similar size). A tile over very many cells (huge, inverted or unbounded) is checked
    by every query. Answers are exact (:meth:`TileInfo.overlaps`), in the order of ``tiles``.
    """

    MOST_CELLS = 64  # a tile covering more cells is checked by every query

    def __init__(self, tiles: Sequence[TileInfo]) -> None:
        self.tiles = list(tiles)
        sides = sorted(
            max(t.maxs[0] - t.mins[0], t.maxs[1] - t.mins[1]) for t in self.tiles if _finite(t)
        )
        self.cell = sides[len(sides) // 2] if sides and sides[len(sides) // 2] > 0 else 1.0
        self.x0, self.y0 = next(((t.mins[0], t.mins[1]) for t in self.tiles if _finite(t)), (0, 0))
        self.cells: dict[tuple[int, int], list[int]] = {}
        self.large: list[int] = []
        for i, t in enumerate(self.tiles):
            span = self._span(t.mins, t.maxs, 0.0)
            if span is None:
                self.large.append(i)
                continue
            (i0, i1), (j0, j1) = span
            for ci in range(i0, i1 + 1):
                for cj in range(j0, j1 + 1):
                    self.cells.setdefault((ci, cj), []).append(i)

    def _span(
        self, mins: Sequence[float], maxs: Sequence[float], buffer: float
    ) -> tuple[tuple[int, int], tuple[int, int]] | None:
        """The cell ranges of a box grown by ``buffer``; None when it covers too many."""
        spans = []
        for k, origin in ((0, self.x0), (1, self.y0)):
            lo = (mins[k] - buffer - origin) / self.cell
            hi = (maxs[k] + buffer - origin) / self.cell
            if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
                return None  # inverted or unbounded: checked against every tile
            spans.append((math.floor(lo), math.floor(hi)))
        (i0, i1), (j0, j1) = spans
        if (i1 - i0 + 1) * (j1 - j0 + 1) > self.MOST_CELLS:
            return None
        return (i0, i1), (j0, j1)

    def candidates(self, tile: TileInfo, buffer: float) -> list[int]:
        """Indices (ascending) of every tile whose footprint may come within ``buffer`` m of
        ``tile``'s: those filed in the cells the grown footprint covers, and the large ones."""
        span = self._span(tile.mins, tile.maxs, buffer)
        if span is None or len(self.large) >= len(self.tiles):
            return list(range(len(self.tiles)))
        (i0, i1), (j0, j1) = span
        seen = set(self.large)
        for ci in range(i0, i1 + 1):
            for cj in range(j0, j1 + 1):
                seen.update(self.cells.get((ci, cj), ()))
        return sorted(seen)

    def near(self, tile: TileInfo, buffer: float) -> list[int]:
        """Indices (ascending) of the tiles whose footprint comes within ``buffer`` m of
        ``tile``'s (``tile`` itself included when it is one of them)."""
        return [i for i in self.candidates(tile, buffer) if tile.overlaps(self.tiles[i], buffer)]


def _finite(t: TileInfo) -> bool:
    return all(math.isfinite(v) for v in t.mins[:2] + t.maxs[:2])


def neighbour_table(infos: Sequence[TileInfo], buffer: float) -> dict[Path, tuple[Path, ...]]:
    """For each tile, the others whose header footprint comes within ``buffer`` m. Of tiles
    that cover the same footprint (duplicates) one at most is a neighbour, and never a tile's
    own duplicate, so no point is counted twice."""
    grid = FootprintIndex(infos)
    table = {}
    for a in infos:
        keep: list[TileInfo] = []
        for b in (infos[i] for i in grid.near(a, buffer)):
            if b.path == a.path or a.same_area(b):
                continue
            if not any(b.same_area(c) for c in keep):
                keep.append(b)
        table[a.path] = tuple(b.path for b in keep)
    return table


def _pairs(tiles: Sequence[TileInfo], grid: FootprintIndex | None) -> list[tuple[int, int]]:
    grid = FootprintIndex(tiles) if grid is None else grid
    return [
        (i, j)
        for i, a in enumerate(tiles)
        for j in grid.candidates(a, SAME_AREA_TOL)
        if j > i and a.same_area(tiles[j])
    ]


def duplicate_pairs(
    tiles: Sequence[TileInfo], grid: FootprintIndex | None = None
) -> list[tuple[TileInfo, TileInfo]]:
    """Pairs ``(a, b)``, ``a`` before ``b`` in ``tiles``, that cover the same footprint."""
    return [(tiles[i], tiles[j]) for i, j in _pairs(tiles, grid)]


def duplicate_groups(
    tiles: Sequence[TileInfo], grid: FootprintIndex | None = None
) -> list[list[TileInfo]]:
    """Groups of two or more tiles that cover the same footprint, in the order of ``tiles``:
    each tile joins the first group whose first tile it duplicates."""
    earlier: dict[int, list[int]] = {}
    for i, j in _pairs(tiles, grid):
        earlier.setdefault(j, []).append(i)
    heads: dict[int, list[TileInfo]] = {}
    groups = []
    for j, t in enumerate(tiles):
        head = next((i for i in earlier.get(j, ()) if i in heads), None)
        if head is None:
            heads[j] = [t]
            groups.append(heads[j])
        else:
            heads[head].append(t)
    return [g for g in groups if len(g) > 1]
