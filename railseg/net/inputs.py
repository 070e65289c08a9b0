"""Per-point input features of the network: one function for training and for inference.

``point_features(xyz_local, intensity, return_number, number_of_returns) -> (N, F) float32``
in the order of :data:`FEATURES`:

- ``x``, ``y``, ``z``: the coordinates as given, divided by :data:`XY_SCALE` / :data:`Z_SCALE`.
  They must be in the model frame: for the ``als`` preset a crop or block minus
  :func:`crop_offset` (its xy centre and median height), for ``scan`` the sensor frame
  (offset zero). Training crops and inference blocks both go through :func:`crop_offset`.
- ``intensity``: integer intensities / 65535 (LAS), float intensities as given (KITTI, 0-1),
  clipped to [0, 2]; zeros where absent. With ``intensity_norm="median"`` (the ``als``
  preset) they are divided by twice the median of the positive ones among the points given
  (the crop or block), then clipped to [0, 2]: the feature no longer depends on the sensor's
  or the file's intensity scale (a shipped model that read raw counts lost nearly every rail at
  half or twice the training scale: ``bench/results/net_intensity.md``). With ``"local"``
  they are divided by twice the median of the positive ones in the point's xy cell of
  ``readings.LOCAL_CELL`` instead: a rail is bright against its own bed, a bright road or
  platform is not against itself. :mod:`railseg.net.readings` reads both columns.
- ``return_number``: 0 for the first return, 1 for the last of several ((r-1)/(n-1));
  ``number_of_returns``: min(n, 7) / 7; zeros where absent, and always with
  ``returns="ignore"`` (``NetConfig.returns``): a model that read them took every point of
  several returns for a wire and lost every wire on a survey that numbers one return a
  pulse (``docs/network.md``, "Zero-shot").
- ``height``: height above the local ground, tanh(h / 10); ``height_near`` tanh(h / 0.5)
  (rail heads stand 0.15-0.2 m above the bed). The ground is the low quantile of each
  occupied ``GROUND_CELL`` cell, then the minimum over its 3x3 occupied neighbours (sparse
  cells from :mod:`railseg.features`: memory follows the points, not the area).
- ``height_cell``: height above the low quantile of the point's ``COLUMN_CELL`` xy cell,
  tanh(h / 0.3): a rail head stands out of the ballast of its own cell;
  ``column_span``: the cell's high minus low quantile, tanh(span / 5): a mast is a tall,
  narrow column (the wires above a track are one too, but with a gap below them).
- ``linearity``, ``planarity``, ``scattering``, ``verticality``: eigenvalue features of the
  points in the same ``EIGEN_VOXEL`` voxel (zeros where a voxel holds fewer than 3 points).
"""

from __future__ import annotations

from typing import Literal, get_args

import numpy as np

from railseg.features import (
    above_plane,
    ground_plane,
    group_covariance,
    group_quantiles,
    occupied_cells,
)
from railseg.net.readings import intensity_feature, returns_features
from railseg.net.segments import Segments
from railseg.net.voxels import group_keys, pack_coords

FEATURES: tuple[str, ...] = (
    "x",
    "y",
    "z",
    "intensity",
    "return_number",
    "number_of_returns",
    "height",
    "height_near",
    "height_cell",
    "column_span",
    "linearity",
    "planarity",
    "scattering",
    "verticality",
)
XY_SCALE = 25.0  # m: a 60 m block spans about [-1.2, 1.2]
Z_SCALE = 10.0
GROUND_CELL = 1.5  # m
GROUND_QUANTILE = 0.05
EIGEN_VOXEL = 1.0  # m
COLUMN_CELL = 1.0  # m
COLUMN_QUANTILES = [0.1, 0.9]


def crop_offset(xyz: np.ndarray, preset: str) -> np.ndarray:
    """(3,) float64 offset to subtract before :func:`point_features`.

    ``als``: the xy centre of the bounds and the median height (a crop's features do not
    depend on where in the tile it lies); ``scan``: zero (the sensor frame carries range).
    """
    xyz = np.asarray(xyz)
    if preset == "scan" or len(xyz) == 0:
        return np.zeros(3)
    mid = [(float(xyz[:, k].min()) + float(xyz[:, k].max())) / 2 for k in range(2)]
    return np.array([*mid, float(np.median(xyz[:, 2]))])


def crop_offsets(xyz: np.ndarray, preset: str, segments: Segments) -> np.ndarray:
    """(G, 3) float64: :func:`crop_offset` of each run of ``segments`` (packed blocks)."""
    xyz = np.asarray(xyz, np.float64)
    if preset == "scan":
        return np.zeros((len(segments), 3))
    mid = [(segments.min(xyz[:, k]) + segments.max(xyz[:, k])) / 2 for k in range(2)]
    return np.column_stack([*mid, segments.median(xyz[:, 2])])


def ground_height(
    xyz: np.ndarray, cell: float = GROUND_CELL, segments: Segments | None = None
) -> np.ndarray:
    """Per point (N,) float32: the local ground (low quantile per cell, min of 3x3 cells);
    of each run apart when ``segments`` are given (packed blocks)."""
    if segments is not None:
        return _segment_ground(xyz, cell, segments)
    ids, keys, _ = occupied_cells(xyz[:, :2], cell)
    low = group_quantiles(ids, xyz[:, 2], [GROUND_QUANTILE])[:, 0]
    packed, bits = pack_coords(np.column_stack([keys + 1, np.zeros(len(keys), np.int64)]))
    order = np.argsort(packed)
    sk = np.append(packed[order], np.iinfo(np.int64).max)
    best = low.copy()
    sx, sy = 1 << (bits[1] + bits[2]), 1 << bits[2]
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            if dx == dy == 0:
                continue
            q = packed + dx * sx + dy * sy
            pos = np.searchsorted(sk[:-1], q)
            hit = sk[pos] == q
            np.minimum(
                best, np.where(hit, low[order[np.minimum(pos, len(order) - 1)]], np.inf), out=best
            )
    return best[ids].astype(np.float32)


def _segment_ground(xyz: np.ndarray, cell: float, segments: Segments) -> np.ndarray:
    """:func:`ground_height` of each run of ``segments`` apart, all at once."""
    ids, keys, step = segments.cells(xyz[:, :2], cell)
    low = segments.quantiles(ids, xyz[:, 2], [GROUND_QUANTILE])[:, 0]
    sk = np.append(keys, np.iinfo(np.int64).max)
    best = low.copy()
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            if dx == dy == 0:
                continue
            q = keys + dx * step + dy
            pos = np.searchsorted(keys, q)
            hit = sk[pos] == q
            np.minimum(best, np.where(hit, low[np.minimum(pos, len(keys) - 1)], np.inf), out=best)
    return best[ids].astype(np.float32)


def column_features(
    xyz: np.ndarray, cell: float = COLUMN_CELL, segments: Segments | None = None
) -> np.ndarray:
    """(N, 2) float32 ``height_cell`` and ``column_span`` of each point's xy cell (cells of
    each run of ``segments`` apart, when given)."""
    if segments is None:
        ids, _, _ = occupied_cells(xyz[:, :2], cell)
        q = group_quantiles(ids, xyz[:, 2], COLUMN_QUANTILES)[ids]
    else:
        ids = segments.cells(xyz[:, :2], cell)[0]
        q = segments.quantiles(ids, xyz[:, 2], COLUMN_QUANTILES)[ids]
    cell_h = np.tanh((xyz[:, 2] - q[:, 0]) / 0.3)
    return np.column_stack([cell_h, np.tanh((q[:, 1] - q[:, 0]) / 5.0)]).astype(np.float32)


def eigen_point_features(
    xyz: np.ndarray, voxel: float = EIGEN_VOXEL, segments: Segments | None = None
) -> np.ndarray:
    """(N, 4) float32 linearity, planarity, scattering, verticality of each point's voxel
    (voxels of each run of ``segments`` apart, when given)."""
    c = np.column_stack([np.floor(xyz[:, k] / voxel).astype(np.int64) for k in range(3)])
    if segments is None:
        key, _ = pack_coords(c - c.min(axis=0) + 1)
        _, gid, _ = group_keys(key)
    else:
        gid = segments.voxels(c)
    cnt, _, cov = group_covariance(gid, xyz)
    out = np.zeros((len(cnt), 4), np.float32)
    full = cnt >= 3
    out[full] = shape_features(cov[full])
    return out[gid]


def shape_features(cov: np.ndarray) -> np.ndarray:
    """(G, 4) linearity, planarity, scattering, verticality of (G, 3, 3) covariances.

    The same quantities as :func:`railseg.features.eigen_features`, from the closed-form
    eigenvalues of a symmetric 3x3 matrix (trigonometric method) and the principal direction
    as the widest cross product of two rows of (C - l1 I), on (G,) columns: faster than
    batched ``eigh``.
    """
    a = np.asarray(cov, np.float64)
    xx, yy, zz = a[:, 0, 0], a[:, 1, 1], a[:, 2, 2]
    xy, xz, yz = a[:, 0, 1], a[:, 0, 2], a[:, 1, 2]
    q = (xx + yy + zz) / 3.0
    dx, dy, dz = xx - q, yy - q, zz - q
    p = np.sqrt((dx * dx + dy * dy + dz * dz + 2.0 * (xy * xy + xz * xz + yz * yz)) / 6.0)
    det = dx * (dy * dz - yz * yz) - xy * (xy * dz - yz * xz) + xz * (xy * yz - dy * xz)
    r = np.clip(det / (2.0 * np.where(p > 0, p, 1.0) ** 3), -1.0, 1.0)
    phi = np.arccos(r) / 3.0
    l1 = q + 2.0 * p * np.cos(phi)
    l3 = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    l2 = 3.0 * q - l1 - l3
    l1, l2, l3 = (np.maximum(v, 0.0) for v in (l1, l2, l3))
    # rows of C - l1 I: (ax, xy, xz), (xy, by, yz), (xz, yz, cz); cross products of row pairs
    ax, by, cz = xx - l1, yy - l1, zz - l1
    best_n, best_z = np.zeros(len(a)), np.zeros(len(a))
    row_x, row_y, row_z = (ax, xy, xz), (xy, by, yz), (xz, yz, cz)
    for r0, r1 in ((row_x, row_y), (row_x, row_z), (row_y, row_z)):
        cx = r0[1] * r1[2] - r0[2] * r1[1]
        cy = r0[2] * r1[0] - r0[0] * r1[2]
        cz_ = r0[0] * r1[1] - r0[1] * r1[0]
        n2 = cx * cx + cy * cy + cz_ * cz_
        wider = n2 > best_n
        best_n, best_z = np.where(wider, n2, best_n), np.where(wider, np.abs(cz_), best_z)
    vert = np.where(best_n > 0, best_z / np.sqrt(np.where(best_n > 0, best_n, 1.0)), 0.0)
    top = np.maximum(l1, 1e-12)
    return np.column_stack([(l1 - l2) / top, (l2 - l3) / top, l3 / top, vert])


#: the frame a scan model reads (``NetConfig.frame``): ``sensor``, the scan as the unit wrote
#: it, or ``level``, its heights above the track bed's plane ahead (:func:`model_frame`)
ScanFrame = Literal["sensor", "level"]
SCAN_FRAMES: tuple[str, ...] = get_args(ScanFrame)


def model_frame(xyz: np.ndarray, preset: str, frame: str = "sensor") -> np.ndarray:
    """The points a model of ``preset`` and ``frame`` reads: as given, or for a ``level``
    scan model x and y as given and z above the plane of the track bed ahead
    (:func:`railseg.features.ground_plane`: the mounting height, pitch and roll of the unit
    taken out, so one model reads a scan from 1.5 m or 4 m, pitched down or up, alike)."""
    if frame not in SCAN_FRAMES:
        raise ValueError(f"frame must be one of {SCAN_FRAMES}, got {frame!r}")
    if preset != "scan" or frame == "sensor" or len(xyz) == 0:
        return xyz
    return above_plane(xyz, ground_plane(xyz))


def point_features(
    xyz_local: np.ndarray,
    intensity: np.ndarray | None = None,
    return_number: np.ndarray | None = None,
    number_of_returns: np.ndarray | None = None,
    intensity_norm: str = "raw",
    segments: Segments | None = None,
    returns: str = "read",
) -> np.ndarray:
    """(N, len(FEATURES)) float32 features of points in the model frame (module docstring);
    ``intensity_norm`` and ``returns`` are the model's ``NetConfig.intensity`` and
    ``.returns``. With ``segments`` (packed
    blocks, each in its own frame) every run gets the features it would get alone."""
    xyz = np.asarray(xyz_local, np.float32)
    n = len(xyz)
    out = np.zeros((n, len(FEATURES)), np.float32)
    if n == 0:
        return out
    out[:, 0] = xyz[:, 0] / XY_SCALE
    out[:, 1] = xyz[:, 1] / XY_SCALE
    out[:, 2] = xyz[:, 2] / Z_SCALE
    out[:, 3] = intensity_feature(intensity, n, intensity_norm, segments, xyz)
    out[:, 4], out[:, 5] = returns_features(return_number, number_of_returns, n, returns)
    h = xyz[:, 2] - ground_height(xyz, segments=segments)
    out[:, 6] = np.tanh(h / 10.0)
    out[:, 7] = np.tanh(h / 0.5)
    out[:, 8:10] = column_features(xyz, segments=segments)
    out[:, 10:14] = eigen_point_features(xyz, segments=segments)
    return out
