"""The points of neighbouring tiles within a buffer around a tile, read chunk by chunk.

Only the points inside the grown footprint are kept, so memory grows with the buffer's points,
not with the neighbours' size.

A neighbour is decoded once per process, not once per tile that borders it: the first read of
a file keeps its *border strip*, the points within ``buffer`` m of its header footprint's
edges (everything not strictly inside the footprint shrunk by ``buffer``), in file order. A
later tile whose grown footprint misses the file's inner box finds all of that file's points
it needs in the strip, and takes them with the same mask as a read would: the same points, in
the same order, as the same float64 values. The strips are keyed by the file's identity
(device, inode, size, modification and change times), so a changed file is read afresh, and
held in a least-recently-used cache of at most :data:`CACHE_BYTES`. A tile read as a tile
leaves its own strip there too (:func:`remember`), so a neighbour run after it is not decoded
again for it. A neighbour is decoded for x, y, z and the code only: in LAZ point formats 6-10
each field is compressed apart, and the others (intensity, GPS time, ...) are skipped, which
takes a third off the decoding of a full survey tile.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import laspy
import numpy as np

from railseg.io.las_read import DEFAULT_CHUNK, open_chunks

#: Bytes of border strips a process keeps (25 B a point: float64 xyz and a code).
CACHE_BYTES = 192 * 2**20

_Key = tuple[str, int, int, int, int, int, float]

_SEL = laspy.DecompressionSelection
#: The layers a neighbour is decoded for (LAZ point formats 6-10; others decode everything).
XYZC = _SEL.xy_returns_channel() | _SEL.Z | _SEL.CLASSIFICATION


@dataclass(frozen=True)
class Strip:
    """A file's points within ``buffer`` of its footprint's edges, in file order."""

    xyz: np.ndarray  # float64 (K, 3)
    codes: np.ndarray  # uint8 (K,)
    inner_lo: np.ndarray  # the open box (xy) of the points the strip leaves out
    inner_hi: np.ndarray

    @property
    def nbytes(self) -> int:
        return self.xyz.nbytes + self.codes.nbytes

    def covers(self, lo: np.ndarray, hi: np.ndarray) -> bool:
        """Whether every point of the file within the closed box ``lo``..``hi`` is in the
        strip: the box misses the open inner box (or that box is empty)."""
        return bool(
            np.any(hi <= self.inner_lo)
            or np.any(lo >= self.inner_hi)
            or np.any(self.inner_lo >= self.inner_hi)
        )


class StripCache:
    """Border strips by file identity and buffer, least recently used dropped first."""

    def __init__(self, limit: int = CACHE_BYTES) -> None:
        self.limit = limit
        self.strips: OrderedDict[_Key, Strip] = OrderedDict()
        self.nbytes = 0
        self.hits = self.misses = 0

    def get(self, key: _Key) -> Strip | None:
        strip = self.strips.get(key)
        if strip is not None:
            self.strips.move_to_end(key)
        return strip

    def put(self, key: _Key, strip: Strip) -> None:
        if strip.nbytes > self.limit or key in self.strips:
            return
        self.strips[key] = strip
        self.nbytes += strip.nbytes
        while self.nbytes > self.limit:
            _, old = self.strips.popitem(last=False)
            self.nbytes -= old.nbytes

    def clear(self) -> None:
        self.strips.clear()
        self.nbytes = 0


#: This process's strips (each Dask worker process has its own).
STRIPS = StripCache()
_RUN: list[str] = [""]


def begin_run(token: str) -> None:
    """Drop the cached strips when a new run (another ``token``) starts in this process."""
    if token != _RUN[0]:
        STRIPS.clear()
        _RUN[0] = token


def read_buffer(
    paths: list[Path],
    mins: np.ndarray,
    maxs: np.ndarray,
    buffer: float,
    chunk_size: int = DEFAULT_CHUNK,
    cache: StripCache | None = STRIPS,
) -> tuple[np.ndarray, np.ndarray]:
    """float64 xyz (K, 3) and codes (K,) of the points of ``paths`` within ``buffer`` m of the
    footprint ``mins``..``maxs`` (xy), in the order of ``paths`` and of each file. Raises
    InputError naming a file that cannot be read. ``cache=None`` reads every file."""
    lo = np.asarray(mins, float)[:2] - buffer
    hi = np.asarray(maxs, float)[:2] + buffer
    xyz, codes = [], []
    for path in paths:
        key = _key(Path(path), buffer) if cache is not None else None
        strip = cache.get(key) if key is not None else None
        if strip is not None and strip.covers(lo, hi):
            cache.hits += 1
            keep = _inside(strip.xyz[:, 0], strip.xyz[:, 1], lo, hi)
            parts = [(strip.xyz[keep], strip.codes[keep])]
        else:
            if cache is not None:
                cache.misses += 1
            keep_strip = cache is not None and key is not None and strip is None
            parts, strip = _read(Path(path), lo, hi, buffer, chunk_size, keep_strip, cache)
            if strip is not None and _key(Path(path), buffer) == key:  # unchanged while read
                cache.put(key, strip)
        for p_xyz, p_codes in parts:
            if len(p_codes):
                xyz.append(p_xyz)
                codes.append(p_codes)
    if not xyz:
        return np.zeros((0, 3)), np.zeros(0, np.uint8)
    return np.concatenate(xyz), np.concatenate(codes)


def file_key(path: Path, buffer: float) -> _Key | None:
    """The cache key of ``path``'s strip at ``buffer`` (None when it cannot be stat'ed)."""
    return _key(Path(path), buffer)


def remember(
    key: _Key | None,
    xyz: np.ndarray,
    codes: np.ndarray,
    mins: np.ndarray,
    maxs: np.ndarray,
    cache: StripCache | None = STRIPS,
) -> None:
    """Keep the border strip of a file that was read whole (float64 ``xyz`` and ``codes`` in
    file order, its header's ``mins``/``maxs``), as a read of it would: ``key`` is
    :func:`file_key` taken before the read, and nothing is kept if the file changed since."""
    if cache is None or key is None or cache.get(key) is not None:
        return
    if _key(Path(key[0]), key[-1]) != key:
        return  # changed while it was read
    buffer = key[-1]
    inner_lo = np.asarray(mins, float)[:2] + buffer
    inner_hi = np.asarray(maxs, float)[:2] - buffer
    edge = _edge(xyz[:, 0], xyz[:, 1], inner_lo, inner_hi)
    cache.put(key, Strip(xyz[edge], codes[edge], inner_lo, inner_hi))


def _inside(x: np.ndarray, y: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1])


def _edge(x: np.ndarray, y: np.ndarray, inner_lo: np.ndarray, inner_hi: np.ndarray) -> np.ndarray:
    """The points not strictly inside the inner box: the border strip."""
    return ~((x > inner_lo[0]) & (x < inner_hi[0]) & (y > inner_lo[1]) & (y < inner_hi[1]))


def _read(
    path: Path,
    lo: np.ndarray,
    hi: np.ndarray,
    buffer: float,
    chunk_size: int,
    keep_strip: bool,
    cache: StripCache | None,
) -> tuple[list[tuple[np.ndarray, np.ndarray]], Strip | None]:
    """One file's points in the box ``lo``..``hi`` and, when ``keep_strip``, its border strip
    (None when it would not fit the cache)."""
    parts, ring, ring_bytes = [], [], 0
    with open_chunks(path, chunk_size, False, XYZC) as (header, chunks):
        inner_lo = np.asarray(header.mins, float)[:2] + buffer
        inner_hi = np.asarray(header.maxs, float)[:2] - buffer
        for chunk in chunks:
            x, y = np.asarray(chunk.x), np.asarray(chunk.y)
            keep = _inside(x, y, lo, hi)
            edge = None
            if keep_strip:
                edge = _edge(x, y, inner_lo, inner_hi)
                ring_bytes += 25 * int(np.count_nonzero(edge))
                keep_strip = cache is not None and ring_bytes <= cache.limit
                if not keep_strip:
                    ring, edge = [], None
            if not keep.any() and edge is None:
                continue
            z, cls = np.asarray(chunk.z), np.asarray(chunk.classification, np.uint8)
            if keep.any():
                parts.append((np.column_stack([x[keep], y[keep], z[keep]]), cls[keep]))
            if edge is not None:
                ring.append((np.column_stack([x[edge], y[edge], z[edge]]), cls[edge]))
    if not keep_strip:
        return parts, None
    strip = Strip(
        np.concatenate([r[0] for r in ring]) if ring else np.zeros((0, 3)),
        np.concatenate([r[1] for r in ring]) if ring else np.zeros(0, np.uint8),
        inner_lo,
        inner_hi,
    )
    return parts, strip


def _key(path: Path, buffer: float) -> _Key | None:
    try:
        st = os.stat(path)
    except OSError:
        return None  # the read reports it
    return (str(path), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns, buffer)
