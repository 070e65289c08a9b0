"""The points of neighbouring tiles within a buffer around a tile, read chunk by chunk.

Only the points inside the grown footprint are kept, so memory grows with the buffer's points,
not with the neighbours' size.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railseg.io.las_read import DEFAULT_CHUNK, iter_chunks


def read_buffer(
    paths: list[Path],
    mins: np.ndarray,
    maxs: np.ndarray,
    buffer: float,
    chunk_size: int = DEFAULT_CHUNK,
) -> tuple[np.ndarray, np.ndarray]:
    """float64 xyz (K, 3) and codes (K,) of the points of ``paths`` within ``buffer`` m of the
    footprint ``mins``..``maxs`` (xy). Raises InputError naming a file that cannot be read."""
    lo = np.asarray(mins, float)[:2] - buffer
    hi = np.asarray(maxs, float)[:2] + buffer
    xyz, codes = [], []
    for path in paths:
        for chunk in iter_chunks(path, chunk_size, check_bounds=False):
            x, y = np.asarray(chunk.x), np.asarray(chunk.y)
            keep = (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1])
            if keep.any():
                xyz.append(np.column_stack([x[keep], y[keep], np.asarray(chunk.z)[keep]]))
                codes.append(np.asarray(chunk.classification, np.uint8)[keep])
    if not xyz:
        return np.zeros((0, 3)), np.zeros(0, np.uint8)
    return np.concatenate(xyz), np.concatenate(codes)
