"""Reading LAS 1.2-1.4 and LAZ (point formats 0-10), whole or in chunks, validated."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import laspy
import numpy as np
from laspy.point.record import PackedPointRecord

from railseg.errors import InputError
from railseg.io import las_checks
from railseg.io.las_checks import (
    describe,
    open_checked,
    raw_bounds,
    reraise_fatal,
)

DEFAULT_CHUNK = 1_000_000


@dataclass
class Tile:
    """A tile as read: float64 xyz and codes for the segmenters, raw records for the writer.

    ``records`` are the file's point records exactly as read (chunk by chunk), so that
    :func:`railseg.io.las_write.write_prediction` writes the output without opening or
    decoding the input again. ``None`` when read with ``keep_records=False`` (the writer then
    streams the input once more from :attr:`path`).
    """

    path: Path
    xyz: np.ndarray  # float64 (N, 3), projected coordinates
    classification: np.ndarray  # uint8 (N,), input codes
    header: laspy.LasHeader
    records: list[PackedPointRecord] | None = None

    @property
    def origin(self) -> np.ndarray:
        """A round origin near the tile's minimum corner (whole metres)."""
        return tile_origin(self.header)

    def local_xyz(self) -> np.ndarray:
        """float32 coordinates relative to :attr:`origin`, safe for float32 maths."""
        out, origin = np.empty(self.xyz.shape, np.float32), self.origin
        for k in range(3):  # subtracted in float64, rounded once; no (N, 3) float64 temporary
            np.subtract(self.xyz[:, k], origin[k], out=out[:, k], casting="same_kind")
        return out

    def __len__(self) -> int:
        return len(self.xyz)


def tile_origin(header: laspy.LasHeader) -> np.ndarray:
    """A round origin near the tile's minimum corner (whole metres)."""
    return np.floor(np.asarray(header.mins, dtype=np.float64))


def iter_chunks(
    path: Path | str, chunk_size: int = DEFAULT_CHUNK, check_bounds: bool = True
) -> Iterator[laspy.ScaleAwarePointRecord]:
    """Yield validated chunks of points, in file order (the file opened once).

    Raises :class:`InputError` for any corrupt, truncated or inconsistent file, at the chunk
    where the problem shows (after a full pass, the point count and bounds are checked).
    """
    path = Path(path)
    yield from _chunks(path, open_checked(path), chunk_size, check_bounds)


def _chunks(
    path: Path, reader: laspy.LasReader, chunk_size: int, check_bounds: bool
) -> Iterator[laspy.ScaleAwarePointRecord]:
    """The chunks of an open reader, validated; the reader is closed at the end."""
    header = reader.header
    n_seen = 0
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    with reader:
        it = reader.chunk_iterator(chunk_size)
        while True:
            try:
                chunk = next(it)
            except StopIteration:
                break
            except BaseException as exc:  # noqa: BLE001 - lazrs panics are BaseExceptions
                reraise_fatal(exc)
                if isinstance(exc, OSError):
                    raise InputError(path, f"read failed ({exc.strerror or exc})") from None
                raise InputError(path, describe(exc)) from None
            if len(chunk) == 0:
                break
            n_seen += len(chunk)
            if check_bounds:
                c_lo, c_hi = raw_bounds(header, chunk.array)
                lo, hi = np.minimum(lo, c_lo), np.maximum(hi, c_hi)
            yield chunk
    if n_seen != header.point_count:
        raise InputError(
            path, f"file is truncated: header says {header.point_count} points, read {n_seen}"
        )
    if check_bounds:
        las_checks.check_bounds(path, header, lo, hi)


@contextlib.contextmanager
def open_chunks(
    path: Path | str,
    chunk_size: int = DEFAULT_CHUNK,
    check_bounds: bool = True,
    selection: laspy.DecompressionSelection | None = None,
) -> Iterator[tuple[laspy.LasHeader, Iterator[laspy.ScaleAwarePointRecord]]]:
    """``with open_chunks(path) as (header, chunks):`` the checked header first, then the
    validated chunks as :func:`iter_chunks` gives them; one open, closed on the way out.
    ``selection``: the LAZ layers to decode (point formats 6-10; default all)."""
    path = Path(path)
    reader = open_checked(path)
    if selection is not None:
        reader.decompression_selection = selection  # read when the first chunk is decoded
    chunks = _chunks(path, reader, chunk_size, check_bounds)
    try:
        yield reader.header, chunks
    finally:
        chunks.close()
        reader.close()


def read_header(path: Path | str) -> laspy.LasHeader:
    """Read and check a file's header only."""
    with open_checked(Path(path)) as reader:
        return reader.header


def read_tile(path: Path | str, chunk_size: int = DEFAULT_CHUNK, keep_records: bool = True) -> Tile:
    """Read a whole tile, validated, in chunks, opening and decoding the file once.

    Keeps xyz (float64, 24 B a point), classification and, unless ``keep_records=False``,
    the raw records (the point format's size, 30-40 B a point) for ``write_prediction``.
    """
    path = Path(path)
    reader = open_checked(path)
    header = reader.header
    n = header.point_count
    # A LAZ header's count is not checked against the file size, so grow towards it instead
    # of trusting it with one allocation.
    cap = min(n, 4 * chunk_size) if header.are_points_compressed else n
    xyz = np.empty((cap, 3), dtype=np.float64)
    cls = np.empty(cap, dtype=np.uint8)
    i = 0
    scales, offsets = np.asarray(header.scales), np.asarray(header.offsets)
    records: list[PackedPointRecord] | None = [] if keep_records else None
    for chunk in _chunks(path, reader, chunk_size, check_bounds=False):
        m = len(chunk)
        if records is not None:
            records.append(PackedPointRecord(chunk.array, header.point_format))
        if i + m > len(xyz):
            cap = min(n, max(2 * len(xyz), i + m))
            xyz = _grow(xyz, cap)
            cls = _grow(cls, cap)
        for k, name in enumerate("XYZ"):
            np.multiply(chunk.array[name], scales[k], out=xyz[i : i + m, k])
            xyz[i : i + m, k] += offsets[k]
        cls[i : i + m] = chunk.classification
        i += m
    cols = [xyz[:, k] for k in range(3)]
    lo, hi = np.array([c.min() for c in cols]), np.array([c.max() for c in cols])
    las_checks.check_bounds(path, header, lo, hi)
    return Tile(path=path, xyz=xyz, classification=cls, header=header, records=records)


def _grow(a: np.ndarray, rows: int) -> np.ndarray:
    out = np.empty((rows, *a.shape[1:]), dtype=a.dtype)
    out[: len(a)] = a
    return out
