"""How a model reads a file's intensity and return numbers (``NetConfig.intensity`` and
``.returns``): the ``intensity``, ``return_number`` and ``number_of_returns`` columns of
:func:`railseg.net.inputs.point_features`, whose docstring says what each reading gives."""

from __future__ import annotations

from typing import Literal, get_args

import numpy as np

from railseg.features import occupied_cells
from railseg.net.segments import Segments, group_median

LOCAL_CELL = 4.0  # m: ``intensity="local"`` divides by twice the median of this xy cell


#: the intensity feature's reading (``NetConfig.intensity``)
IntensityNorm = Literal["raw", "median", "local"]
INTENSITY_NORMS: tuple[str, ...] = get_args(IntensityNorm)


def _local_half(xyz: np.ndarray, f: np.ndarray, segments: Segments | None) -> np.ndarray:
    """Twice the median positive intensity of each point's ``LOCAL_CELL`` xy cell (NaN where
    the cell has none); cells of each run of ``segments`` apart."""
    if segments is None:
        ids = occupied_cells(xyz[:, :2], LOCAL_CELL)[0]
    else:
        ids = segments.cells(xyz[:, :2], LOCAL_CELL)[0]
    return 2 * group_median(ids, f, int(ids.max()) + 1, f > 0)[ids]


def intensity_feature(
    v: np.ndarray | None,
    n: int,
    norm: str = "raw",
    segments: Segments | None = None,
    xyz: np.ndarray | None = None,
) -> np.ndarray:
    if norm not in INTENSITY_NORMS:
        raise ValueError(f"intensity_norm must be one of {INTENSITY_NORMS}, got {norm!r}")
    if v is None:
        return np.zeros(n, np.float32)
    v = np.asarray(v)
    f = v.astype(np.float32) / 65535.0 if np.issubdtype(v.dtype, np.integer) else v
    f = np.nan_to_num(np.asarray(f, np.float32), nan=0.0, posinf=0.0, neginf=0.0)
    if norm == "local":
        half = _local_half(xyz, f, segments)
        f = np.where(np.isnan(half), np.float32(0.0), f / np.where(half > 0, half, 1.0))
    elif norm == "median" and segments is not None:  # each run by its own median
        half = 2.0 * segments.median(f, f > 0)[segments.gid]
        f = np.where(np.isnan(half), np.float32(0.0), f / half)
    elif norm == "median":
        pos = f[f > 0]
        if not len(pos):
            return np.zeros(n, np.float32)
        f = f / (2.0 * float(np.median(pos)))
    return np.clip(f, 0.0, 2.0).astype(np.float32)


#: whether a model reads the return numbers (``NetConfig.returns``)
ReturnsUse = Literal["read", "ignore"]
RETURNS_USES: tuple[str, ...] = get_args(ReturnsUse)


def returns_features(
    rn: np.ndarray | None, nr: np.ndarray | None, n: int, use: str = "read"
) -> tuple[np.ndarray, ...]:
    if use not in RETURNS_USES:
        raise ValueError(f"returns must be one of {RETURNS_USES}, got {use!r}")
    if rn is None or nr is None or use == "ignore":
        return np.zeros(n, np.float32), np.zeros(n, np.float32)
    r = np.asarray(rn, np.float32)
    m = np.maximum(np.asarray(nr, np.float32), 1.0)
    order = np.clip((r - 1.0) / np.maximum(m - 1.0, 1.0), 0.0, 1.0)
    return order.astype(np.float32), (np.minimum(m, 7.0) / 7.0).astype(np.float32)
