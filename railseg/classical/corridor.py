"""The corridor of a tile: its detected tracks and every point's place relative to them.

Built once per tile by the robust pipeline (:func:`railseg.classical.pipeline.run_stages`) and
handed to the rail, wire and mast stages, so that "nearest track axis" has one implementation:

- :meth:`Corridor.near`: a cheap prefilter. Each point's approximate height above and distance
  to the nearest axis, sampled at the centre of its 2 m cell; a cell adds at most 1.42 m of
  distance and ~0.05 m of height (2.5 % grade). Only occupied cells are computed, so memory
  follows the points, not the tile's area.
- :meth:`Corridor.frame`: the exact :class:`~railseg.features.AxisFrame` (track id, station s,
  lateral d, height h above rail top) of the points a stage keeps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from railseg.classical.tracks import Track
from railseg.features import AxisFrame, axis_frame, compact_cells, xy_bounds

#: Prefilter cell edge (m).
CELL = 2.0
#: Largest distance a point may be from its cell centre (m), the prefilter's slack.
SLACK = 1.5


@dataclass
class Corridor:
    """The tracks of one tile and, per point, approximate height above and distance to them."""

    tracks: list[Track]
    origin: np.ndarray  # (2,) xy minimum of all points: the lattice origin of stage grids
    h: np.ndarray  # float32 (N,) height above the nearest axis vertex of the point's cell
    dist: np.ndarray  # float32 (N,) distance of the point's cell centre to the nearest axis

    @classmethod
    def build(cls, xyz: np.ndarray, tracks: list[Track]) -> Corridor:
        """Sample the nearest-axis height and distance of every point of ``xyz`` (N, 3)."""
        n = len(xyz)
        if n == 0:
            return cls(tracks, np.zeros(2), np.zeros(0, np.float32), np.zeros(0, np.float32))
        mins = xy_bounds(xyz)[0]
        if not tracks:
            inf = np.full(n, np.inf, np.float32)
            return cls(tracks, mins, np.asarray(xyz[:, 2], np.float32), inf)
        x0, y0, inv = float(mins[0]), float(mins[1]), 1.0 / CELL
        ix = ((xyz[:, 0] - x0) * inv).astype(np.int32)
        iy = ((xyz[:, 1] - y0) * inv).astype(np.int32)
        ids, keys = compact_cells(ix.astype(np.int64), iy.astype(np.int64))
        centres = np.column_stack([x0 + (keys[:, 0] + 0.5) * CELL, y0 + (keys[:, 1] + 0.5) * CELL])
        verts = np.concatenate([t.axis for t in tracks])
        d, j = cKDTree(verts[:, :2]).query(centres)
        ref_z, dist = verts[j, 2].astype(np.float32), d.astype(np.float32)
        return cls(tracks, mins, xyz[:, 2] - ref_z[ids], dist[ids])

    def near(self, reach: float, lo: float = -np.inf, hi: float = np.inf) -> np.ndarray:
        """Indices of points maybe within ``reach`` m of an axis and ``lo``..``hi`` m above."""
        ok = self.dist < reach + SLACK
        if np.isfinite(lo):
            ok &= self.h > lo - 0.1
        if np.isfinite(hi):
            ok &= self.h < hi + 0.1
        return np.flatnonzero(ok)

    def frame(self, xyz: np.ndarray) -> AxisFrame:
        """Exact station, lateral offset, height above rail top and track id of (K, 3) points."""
        return axis_frame([t.axis for t in self.tracks], np.asarray(xyz, np.float64))
