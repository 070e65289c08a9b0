"""What the Python API accepts, turned into what the command line's code reads.

A tile comes as a path (read exactly as ``railseg segment`` reads it), a ``laspy.LasData``, a
numpy array of columns ``x, y, z[, intensity[, return_number[, number_of_returns]]]``, or a
mapping with ``xyz`` and optional ``intensity``, ``return_number``, ``number_of_returns`` and
``classification`` arrays (settings: :func:`railseg.config.as_settings`). Bad input is an
:class:`~railseg.errors.InputError` with a one-line message.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import laspy
import numpy as np
from laspy.point.record import PackedPointRecord

from railseg.errors import InputError
from railseg.io.las import Tile, read_tile

#: the name that in-memory points go by in messages
IN_MEMORY = "<points>"
#: columns of an array input after x, y, z, with their LAS dimension and largest value
COLUMNS = (("intensity", 65535), ("return_number", 15), ("number_of_returns", 15))
#: the coordinate resolution of in-memory points (m): they are held as a LAS file holds them
SCALE = 0.001

TileData = str | Path | laspy.LasData | np.ndarray | Mapping[str, Any]


def tile_of(data: TileData, chunk_size: int) -> Tile:
    """A :class:`~railseg.io.las.Tile` of any input the API accepts (module docstring).

    Example::

        tile = tile_of(np.column_stack([x, y, z]), 1_000_000)
    """
    if isinstance(data, str | Path):
        return read_tile(data, chunk_size)
    if isinstance(data, laspy.LasData):
        return _from_las(data, chunk_size)
    if isinstance(data, Mapping):
        return _from_las(_las_of(**_fields_of(data)), chunk_size)
    if isinstance(data, np.ndarray):
        return _from_las(_las_of(**_fields_of_array(data)), chunk_size)
    raise InputError(IN_MEMORY, f"cannot segment {_kind(data)}: pass a path, LasData or array")


def _kind(obj: object) -> str:
    return f"a {type(obj).__module__}.{type(obj).__qualname__}".replace("builtins.", "")


def _fields_of_array(a: np.ndarray) -> dict[str, np.ndarray]:
    if a.ndim != 2 or not 3 <= a.shape[1] <= 3 + len(COLUMNS):
        raise InputError(
            IN_MEMORY,
            f"points must be an (N, 3) to (N, 6) array (x, y, z, intensity, return_number, "
            f"number_of_returns), got shape {a.shape}",
        )
    out = {"xyz": a[:, :3]}
    for k, (name, _) in enumerate(COLUMNS[: a.shape[1] - 3]):
        out[name] = a[:, 3 + k]
    return out


def _fields_of(m: Mapping[str, Any]) -> dict[str, np.ndarray]:
    known = {"xyz", "classification", *(name for name, _ in COLUMNS)}
    if unknown := sorted(set(m) - known):
        raise InputError(IN_MEMORY, f"unknown field(s) {', '.join(unknown)}; use {sorted(known)}")
    if "xyz" not in m:
        raise InputError(IN_MEMORY, "the mapping has no 'xyz' (N, 3) array")
    out = {k: np.asarray(v) for k, v in m.items()}
    if out["xyz"].ndim != 2 or out["xyz"].shape[1] != 3:
        raise InputError(IN_MEMORY, f"'xyz' must be an (N, 3) array, got {out['xyz'].shape}")
    return out


def _las_of(xyz: np.ndarray, **fields: np.ndarray) -> laspy.LasData:
    """In-memory points as the LAS 1.4 (point format 6, 1 mm) data a file would hold."""
    if not np.issubdtype(xyz.dtype, np.number):
        raise InputError(IN_MEMORY, f"coordinates must be numbers, not {xyz.dtype}")
    xyz = np.asarray(xyz, np.float64)
    if not np.isfinite(xyz).all():
        bad = int((~np.isfinite(xyz)).any(axis=1).sum())
        raise InputError(IN_MEMORY, f"{bad} point(s) have NaN or infinite coordinates")
    n = len(xyz)
    header = laspy.LasHeader(point_format=6, version="1.4")
    header.scales = np.full(3, SCALE)
    header.offsets = np.floor(xyz.min(axis=0)) if n else np.zeros(3)
    if n and (np.abs(xyz - header.offsets) / SCALE).max() >= 2**31:
        raise InputError(IN_MEMORY, "the points span more than 2,000 km: not one tile")
    rec = laspy.ScaleAwarePointRecord.zeros(n, header=header)
    rec.x, rec.y, rec.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    limits = {**dict(COLUMNS), "classification": 255}
    for name, values in fields.items():
        values = np.asarray(values)
        if values.shape != (n,):
            raise InputError(IN_MEMORY, f"'{name}' must have one value per point ({n})")
        ok = np.isfinite(values) & (values >= 0) & (values <= limits[name]) if n else True
        if not np.all(ok) or (n and not np.all(values == np.round(values))):
            raise InputError(IN_MEMORY, f"'{name}' must be whole numbers in 0-{limits[name]}")
        rec[name] = values.astype(np.uint16 if name == "intensity" else np.uint8)
    las = laspy.LasData(header, rec)
    las.update_header()
    return las


def _from_las(las: laspy.LasData, chunk_size: int) -> Tile:
    """A Tile over the records of ``las`` (not modified: its header is copied), in the chunks
    that :func:`~railseg.io.las.read_tile` would read (the writer's statistics of the extra
    dimensions are kept per chunk, so the file written is the same byte for byte)."""
    header = copy.deepcopy(las.header)
    points = las.points
    n = len(points)
    xyz = (
        np.column_stack([np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)])
        if n
        else (np.zeros((0, 3)))
    )
    inside = n == 0 or (
        np.all(xyz.min(axis=0) >= np.asarray(header.mins) - 0.5 * np.asarray(header.scales))
        and np.all(xyz.max(axis=0) <= np.asarray(header.maxs) + 0.5 * np.asarray(header.scales))
    )
    if header.point_count != n or not inside:  # a header left stale by edits to the points
        header.update(points)
    fmt, raw = header.point_format, points.array
    records = [PackedPointRecord(raw[i : i + chunk_size], fmt) for i in range(0, n, chunk_size)]
    codes = np.asarray(points.classification, np.uint8)
    return Tile(Path(IN_MEMORY), xyz, codes, header, records)
