"""Neighbourhood geometry shared by the rule-based stages and the network.

Everything is vectorised over grid cells or voxels (sort-based grouping, ``bincount`` moment
sums, batched ``eigvalsh``), so a 2M-point tile costs a few tenths of a second. Inputs are
local coordinates (tile origin subtracted).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage


def xy_bounds(xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(2,) minimum and maximum of x and y (column by column: an axis-0 reduction of an
    (N, 3) array is ten times slower)."""
    cols = [np.asarray(xyz)[:, k] for k in range(2)]
    return np.array([c.min() for c in cols]), np.array([c.max() for c in cols])


def cell_ids(xy: np.ndarray, cell: float, lo: np.ndarray | None = None) -> tuple[np.ndarray, tuple]:
    """Flat 2D cell id per point and the grid (lo, shape) it indexes."""
    xy = np.asarray(xy)
    if len(xy) == 0:
        lo = np.full(2, np.nan) if lo is None else np.asarray(lo, float)
        return np.zeros(0, np.int64), (lo, (0, 0))
    lo = np.floor(xy_bounds(xy)[0] / cell) * cell if lo is None else np.asarray(lo, float)
    i, j = (np.floor((xy[:, k] - lo[k]) / cell).astype(np.int64) for k in range(2))
    shape = (int(i.max()) + 1, int(j.max()) + 1)
    i *= shape[1]
    i += j
    return i, (lo, shape)


def group_quantiles(ids: np.ndarray, values: np.ndarray, qs: list[float]) -> np.ndarray:
    """Quantiles of ``values`` per group id (ids in 0..G-1), shape (G, len(qs)); NaN if empty.

    One sort of int64 (id, value in mm, index) keys (an argsort of (id, value) where they do
    not fit in 63 bits); the q-quantile is the element at floor(q * (count - 1)).
    """
    ids = np.asarray(ids, dtype=np.int64)
    n, n_groups = len(ids), int(ids.max()) + 1 if len(ids) else 0
    v = np.asarray(values, dtype=np.float64)
    vq = np.round((v - (v.min() if n else 0.0)) * 1000.0).astype(np.int64)
    np.minimum(vq, (1 << 32) - 1, out=vq)
    ib, vb, gb = (int(b).bit_length() for b in (max(n - 1, 0), vq.max() if n else 0, n_groups))
    if ib + vb + gb <= 63:  # sorting keys is ~3x faster than an argsort
        key = (ids << (vb + ib)) | (vq << ib) | np.arange(n)
        key.sort()
        order = key & ((1 << ib) - 1)
    else:
        order = np.argsort((ids << 32) | vq)
    counts = np.bincount(ids, minlength=n_groups)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    out = np.full((n_groups, len(qs)), np.nan)
    has = counts > 0
    values = np.asarray(values)
    for k, q in enumerate(qs):
        pos = starts[has] + np.floor(q * (counts[has] - 1)).astype(np.int64)
        out[has, k] = values[order[pos]]
    return out


def voxel_ids(xyz: np.ndarray, voxel: float) -> tuple[np.ndarray, np.ndarray]:
    """Dense voxel index per point (0..V-1) and the integer voxel keys (V, 3)."""
    ijk = np.floor(np.asarray(xyz) / voxel).astype(np.int64)
    keys, inv = np.unique(ijk, axis=0, return_inverse=True)
    return inv.ravel(), keys


def group_covariance(ids: np.ndarray, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Counts (G,), means (G, 3) and covariances (G, 3, 3) of points grouped by id."""
    ids = np.asarray(ids, dtype=np.int64)
    g = int(ids.max()) + 1 if len(ids) else 0
    x = np.asarray(xyz, dtype=np.float64)
    x = x - x.mean(axis=0) if len(x) else x  # better conditioned sums
    cnt = np.bincount(ids, minlength=g).astype(np.float64)
    safe = np.maximum(cnt, 1.0)
    mean = np.stack([np.bincount(ids, x[:, k], g) for k in range(3)], 1) / safe[:, None]
    cov = np.empty((g, 3, 3))
    for a in range(3):
        for b in range(a, 3):
            s = np.bincount(ids, x[:, a] * x[:, b], g) / safe - mean[:, a] * mean[:, b]
            cov[:, a, b] = cov[:, b, a] = s
    return cnt, mean + (np.asarray(xyz, np.float64).mean(axis=0) if len(x) else 0.0), cov


def eigen_features(cov: np.ndarray) -> dict[str, np.ndarray]:
    """Eigenvalues λ1≥λ2≥λ3 and the usual shape features of (G, 3, 3) covariances.

    ``linearity`` (λ1-λ2)/λ1, ``planarity`` (λ2-λ3)/λ1, ``scattering`` λ3/λ1, ``change``
    λ3/(λ1+λ2+λ3), ``verticality`` |z| of the principal direction (1 = vertical line).
    """
    w, v = np.linalg.eigh(cov)
    lam = np.clip(w[:, ::-1], 0.0, None)
    l1 = np.maximum(lam[:, 0], 1e-12)
    return {
        "lambda": lam,
        "linearity": (lam[:, 0] - lam[:, 1]) / l1,
        "planarity": (lam[:, 1] - lam[:, 2]) / l1,
        "scattering": lam[:, 2] / l1,
        "change": lam[:, 2] / np.maximum(lam.sum(axis=1), 1e-12),
        "verticality": np.abs(v[:, 2, 2]),
        "direction": v[:, :, 2],
    }


def knn_neighbourhoods(
    xyz: np.ndarray, centres: np.ndarray, radius: float, k: int, workers: int = 2
) -> tuple[np.ndarray, np.ndarray]:
    """Up to ``k`` neighbours of each centre within ``radius``: indices (M, k), valid mask."""
    from scipy.spatial import cKDTree

    tree = cKDTree(xyz)
    d, idx = tree.query(centres, k=k, distance_upper_bound=radius, workers=workers)
    valid = np.isfinite(d)
    return np.where(valid, idx, 0), valid


def padded_covariance(xyz: np.ndarray, idx: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Covariances (M, 3, 3) of padded neighbourhoods (from :func:`knn_neighbourhoods`)."""
    p = np.asarray(xyz, np.float64)[idx]
    w = valid.astype(np.float64)[..., None]
    n = np.maximum(w.sum(axis=1), 1.0)
    mean = (p * w).sum(axis=1) / n
    d = (p - mean[:, None]) * w
    return np.einsum("mki,mkj->mij", d, d) / n[:, :, None]


@dataclass
class GroundGrid:
    """A local ground level on a 2D grid; call it with (K, 2) local xy to get (K,) z."""

    lo: np.ndarray
    cell: float
    z: np.ndarray  # (nx, ny), holes filled

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        ij = np.floor((np.asarray(xy)[:, :2] - self.lo) / self.cell).astype(np.int64)
        i = np.clip(ij[:, 0], 0, self.z.shape[0] - 1)
        j = np.clip(ij[:, 1], 0, self.z.shape[1] - 1)
        return self.z[i, j]


def ground_grid(
    xyz: np.ndarray,
    cell: float = 1.0,
    quantile: float = 0.1,
    max_step: float = 0.6,
    mask: np.ndarray | None = None,
) -> GroundGrid:
    """Low-quantile ground level per cell, with raised cells (roofs, canopies) removed.

    ``mask`` selects the points to use (e.g. pre-classified ground). A cell more than
    ``max_step`` per cell of distance (at most 4 m) above the lowest cell within 1, 3 and 7
    cells is treated as off-ground, and holes take the nearest valid cell.
    """
    pts = xyz if mask is None else xyz[mask]
    ids, (lo, shape) = cell_ids(pts, cell)
    q = group_quantiles(ids, pts[:, 2], [quantile])[:, 0]
    z = np.full(shape[0] * shape[1], np.nan)
    z[: len(q)] = q
    z = z.reshape(shape)
    for size in (3, 7, 15):  # growing windows reach the middle of wide roofs
        zmin = ndimage.minimum_filter(np.where(np.isnan(z), np.inf, z), size=size)
        z = np.where(z - zmin > min(max_step * (size // 2), 4.0) + 0.5, np.nan, z)
    bad = np.isnan(z)
    if bad.all():
        z = np.zeros_like(z)
    elif bad.any():
        _, (ii, jj) = ndimage.distance_transform_edt(bad, return_indices=True)
        z = z[ii, jj]
    return GroundGrid(lo, cell, z)


# --- Corridor geometry (wire/mast stages): heights and (s, d, h) frames of track axes -------


@dataclass
class CorridorGrid:
    """A 2D grid holding, per cell, the nearest track axis z and the distance to it."""

    x0: float
    y0: float
    cell: float
    nx: int
    ny: int
    ref_z: np.ndarray  # float32 (ny * nx,), axis z of the nearest vertex
    dist: np.ndarray  # float32 (ny * nx,), cell centre to the nearest axis vertex (m)

    def cells(self, xy: np.ndarray) -> np.ndarray:
        """Flat cell index of each (K, 2) point (clipped to the grid)."""
        inv = 1.0 / self.cell
        ix = np.clip(((xy[:, 0] - self.x0) * inv).astype(np.int32), 0, self.nx - 1)
        iy = np.clip(((xy[:, 1] - self.y0) * inv).astype(np.int32), 0, self.ny - 1)
        return iy * self.nx + ix

    def sample(self, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Approximate height above the nearest axis and distance to it, per point (cheap)."""
        c = self.cells(xyz)
        return xyz[:, 2] - self.ref_z[c], self.dist[c]


def corridor_grid(
    axes: list[np.ndarray], bounds: tuple[float, float, float, float], cell: float = 2.0
) -> CorridorGrid:
    """Grid over ``bounds`` (xmin, ymin, xmax, ymax) with the nearest-axis z and distance."""
    from scipy.spatial import cKDTree

    x0, y0, x1, y1 = (float(b) for b in bounds)
    nx, ny = max(int(np.ceil((x1 - x0) / cell)), 1), max(int(np.ceil((y1 - y0) / cell)), 1)
    if not axes or sum(len(a) for a in axes) == 0:
        inf = np.full(nx * ny, np.inf, np.float32)
        return CorridorGrid(x0, y0, cell, nx, ny, np.zeros(nx * ny, np.float32), inf)
    verts = np.concatenate(axes)
    gx, gy = np.meshgrid(x0 + (np.arange(nx) + 0.5) * cell, y0 + (np.arange(ny) + 0.5) * cell)
    d, j = cKDTree(verts[:, :2]).query(np.column_stack([gx.ravel(), gy.ravel()]))
    return CorridorGrid(x0, y0, cell, nx, ny, verts[j, 2].astype(np.float32), d.astype(np.float32))


def axis_frame(
    axes: list[np.ndarray], xyz: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(axis id, s along, d lateral (left +), h above axis) per point; the nearest axis wins.

    ``axes`` are (M, 3) polylines with ~1 m vertices; s, d and h are taken on the segment after
    the nearest vertex, so grades and curves do not bias the heights.
    """
    from scipy.spatial import cKDTree

    k = len(xyz)
    if not axes or k == 0:
        return np.full(k, -1), np.full(k, np.nan), np.full(k, np.nan), np.full(k, np.nan)
    verts = np.concatenate(axes)
    owner = np.concatenate([np.full(len(a), i) for i, a in enumerate(axes)])
    tan, s0 = [], []
    for a in axes:
        seg = np.diff(a, axis=0)
        ln = np.maximum(np.linalg.norm(seg[:, :2], axis=1), 1e-9)
        tan.append(np.vstack([seg, seg[-1:]]) / np.r_[ln, ln[-1]][:, None])  # d(x, y, z)/ds
        s0.append(np.r_[0.0, np.cumsum(ln)])
    tan, s0 = np.concatenate(tan), np.concatenate(s0)
    _, j = cKDTree(verts[:, :2]).query(np.asarray(xyz[:, :2], np.float64))
    dxy = xyz[:, :2] - verts[j, :2]
    t = tan[j]
    along = t[:, 0] * dxy[:, 0] + t[:, 1] * dxy[:, 1]
    lateral = t[:, 0] * dxy[:, 1] - t[:, 1] * dxy[:, 0]
    h = xyz[:, 2] - (verts[j, 2] + along * t[:, 2])
    return owner[j], s0[j] + along, lateral, h


def binned_trend(s: np.ndarray, v: np.ndarray, width: float) -> np.ndarray:
    """Robust local trend of v(s): medians in ``width`` bins of s, interpolated linearly."""
    if len(s) == 0:
        return np.zeros(0)
    b = np.floor((s - s.min()) / width).astype(np.int64)
    order = np.lexsort((v, b))
    bs = b[order]
    starts = np.flatnonzero(np.r_[True, bs[1:] != bs[:-1]])
    counts = np.diff(np.r_[starts, len(bs)])
    med = np.asarray(v)[order][starts + (counts - 1) // 2]
    cs = np.add.reduceat(np.asarray(s)[order], starts) / counts
    return np.interp(s, cs, med)
