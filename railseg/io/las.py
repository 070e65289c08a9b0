"""LAS/LAZ reading and writing that users can trust.

Reads LAS 1.2-1.4 and LAZ in point formats 0-10, whole or in chunks, with every failure turned
into an :class:`~railseg.errors.InputError` naming the file. Writes LAS 1.4 with point format
>= 6, atomically, keeping every point in order and every input dimension.
"""

from __future__ import annotations

import copy
import datetime
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import laspy
import numpy as np
from laspy.point.format import PointFormat
from laspy.point.record import PackedPointRecord
from laspy.vlrs.known import ClassificationLookupVlr

from railseg import classes
from railseg.errors import InputError, OutputError
from railseg.io.atomic import atomic_path, check_not_same

#: Point format written for each input format: 0/1 become 6, 2/3 become 7, 4/5 become 9/10.
OUTPUT_FORMAT = {0: 6, 1: 6, 2: 7, 3: 7, 4: 9, 5: 10, 6: 6, 7: 7, 8: 8, 9: 9, 10: 10}
DEFAULT_CHUNK = 1_000_000
PRED_DIMS = tuple(f"prob_{n}" for n in classes.NAMES) + ("entropy",)
_SCAN_ANGLE_UNIT = 0.006  # degrees per unit of the LAS 1.4 scan_angle field


@dataclass
class Tile:
    """The parts of a tile the segmenters need, with xyz kept in float64."""

    path: Path
    xyz: np.ndarray  # float64 (N, 3), projected coordinates
    classification: np.ndarray  # uint8 (N,), input codes
    header: laspy.LasHeader

    @property
    def origin(self) -> np.ndarray:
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


def _reraise_fatal(exc: BaseException) -> None:
    """Let interrupts and exits through; everything else from a parser is the file's fault."""
    if isinstance(exc, KeyboardInterrupt | SystemExit | GeneratorExit | MemoryError):
        raise exc


def _describe(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    msg = text[0] if text else type(exc).__name__
    if "multiple of element size" in msg or "buffer is smaller" in msg:
        return "file is truncated (fewer point records than the header says)"
    return f"not a readable LAS/LAZ file ({msg})"


def _check_header(path: Path, header: laspy.LasHeader) -> None:
    scales, offsets = np.asarray(header.scales), np.asarray(header.offsets)
    if not (np.all(np.isfinite(scales)) and np.all(np.isfinite(offsets))):
        raise InputError(
            path, "header has NaN or infinite scale/offset: coordinates are not finite"
        )
    bounds = np.concatenate([np.asarray(header.mins), np.asarray(header.maxs)])
    if not np.all(np.isfinite(bounds)):
        raise InputError(path, "header has NaN or infinite bounds")
    if np.any(scales <= 0):
        raise InputError(path, f"header has a non-positive coordinate scale {scales.tolist()}")
    if header.point_count == 0:
        raise InputError(path, "file has zero points")
    if header.point_format.id > 10:
        raise InputError(path, f"unsupported point format {header.point_format.id}")
    if not header.are_points_compressed:
        size = path.stat().st_size
        need = header.offset_to_point_data + header.point_count * header.point_format.size
        if size < need:
            raise InputError(
                path,
                f"file is truncated: header says {header.point_count} points "
                f"({need} bytes) but the file has {size} bytes",
            )
        end = header.start_of_first_evlr if header.number_of_evlrs else size
        spare = end - need
        if spare >= header.point_format.size:
            held = (end - header.offset_to_point_data) // header.point_format.size
            raise InputError(
                path, f"header says {header.point_count} points but the file holds {held} records"
            )


_VLR_HEADER, _EVLR_HEADER = 54, 60


def _precheck(path: Path) -> None:
    """Check the header's own layout fields against the file size before laspy parses them.

    A corrupt count of VLRs or EVLRs would otherwise make the parser loop for a very long time.
    """
    size = path.stat().st_size
    with path.open("rb") as f:
        head = f.read(375)
    if len(head) < 4 or head[:4] != b"LASF":
        raise InputError(path, "not a LAS/LAZ file (no LASF signature)")
    if len(head) < 227:
        raise InputError(path, "file is truncated inside the header")
    major, minor = head[24], head[25]
    if major != 1 or minor > 4:
        raise InputError(path, f"unsupported LAS version {major}.{minor}")
    header_size = int(np.frombuffer(head, "<u2", 1, 94)[0])
    to_points = int(np.frombuffer(head, "<u4", 1, 96)[0])
    n_vlrs = int(np.frombuffer(head, "<u4", 1, 100)[0])
    if not 227 <= header_size <= to_points <= size:
        raise InputError(
            path, f"header layout is corrupt (header {header_size} B, points at {to_points} B)"
        )
    if n_vlrs * _VLR_HEADER > to_points - header_size:
        raise InputError(path, f"header claims {n_vlrs} VLRs, more than fit before the points")
    if minor >= 4 and len(head) >= 247:
        start = int(np.frombuffer(head, "<u8", 1, 235)[0])
        n_evlrs = int(np.frombuffer(head, "<u4", 1, 243)[0])
        if n_evlrs and (start < to_points or start + n_evlrs * _EVLR_HEADER > size):
            raise InputError(path, f"header claims {n_evlrs} EVLRs that do not fit in the file")


def _open(path: Path) -> laspy.LasReader:
    if not path.exists():
        raise InputError(path, "no such file")
    if not path.is_file():
        raise InputError(path, "not a file")
    _precheck(path)
    try:
        reader = laspy.open(path)
    except laspy.errors.LaspyException as exc:
        if "backend" in str(exc).lower():
            raise InputError(
                path, "LAZ file but no LAZ backend: pip install 'laspy[lazrs]'"
            ) from None
        raise InputError(path, _describe(exc)) from None
    except BaseException as exc:  # noqa: BLE001 - any parse failure is the file's fault
        _reraise_fatal(exc)
        raise InputError(path, _describe(exc)) from None
    try:
        _check_header(path, reader.header)
        if reader.header.are_points_compressed and not laspy.LazBackend.detect_available():
            raise InputError(path, "LAZ file but no LAZ backend: pip install 'laspy[lazrs]'")
    except BaseException:
        reader.close()
        raise
    return reader


def _check_bounds(path: Path, header: laspy.LasHeader, lo: np.ndarray, hi: np.ndarray) -> None:
    tol = 2 * np.asarray(header.scales) + 1e-3
    if np.any(lo < np.asarray(header.mins) - tol) or np.any(hi > np.asarray(header.maxs) + tol):
        hmin, hmax = np.round(header.mins, 3).tolist(), np.round(header.maxs, 3).tolist()
        dmin, dmax = np.round(lo, 3).tolist(), np.round(hi, 3).tolist()
        raise InputError(path, f"header bounds {hmin}..{hmax} disagree with data {dmin}..{dmax}")


def _raw_bounds(header: laspy.LasHeader, array: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scaled min/max of the raw X, Y, Z integers."""
    scales, offsets = np.asarray(header.scales), np.asarray(header.offsets)
    lo = np.array([array[k].min() for k in "XYZ"]) * scales + offsets
    hi = np.array([array[k].max() for k in "XYZ"]) * scales + offsets
    return lo, hi


def iter_chunks(
    path: Path | str, chunk_size: int = DEFAULT_CHUNK, check_bounds: bool = True
) -> Iterator[laspy.ScaleAwarePointRecord]:
    """Yield validated chunks of points, in file order.

    Raises :class:`InputError` for any corrupt, truncated or inconsistent file, at the chunk
    where the problem shows (after a full pass, the point count and bounds are checked).
    """
    path = Path(path)
    reader = _open(path)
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
                _reraise_fatal(exc)
                raise InputError(path, _describe(exc)) from None
            if len(chunk) == 0:
                break
            n_seen += len(chunk)
            if check_bounds:
                c_lo, c_hi = _raw_bounds(header, chunk.array)
                lo, hi = np.minimum(lo, c_lo), np.maximum(hi, c_hi)
            yield chunk
    if n_seen != header.point_count:
        raise InputError(
            path, f"file is truncated: header says {header.point_count} points, read {n_seen}"
        )
    if check_bounds:
        _check_bounds(path, header, lo, hi)


def read_header(path: Path | str) -> laspy.LasHeader:
    """Read and check a file's header only."""
    with _open(Path(path)) as reader:
        return reader.header


def read_tile(path: Path | str, chunk_size: int = DEFAULT_CHUNK) -> Tile:
    """Read xyz (float64) and classification of a whole tile, validated, in chunks."""
    path = Path(path)
    header = read_header(path)
    n = header.point_count
    # A LAZ header's count is not checked against the file size, so grow towards it instead
    # of trusting it with one allocation.
    cap = min(n, 4 * chunk_size) if header.are_points_compressed else n
    xyz = np.empty((cap, 3), dtype=np.float64)
    cls = np.empty(cap, dtype=np.uint8)
    i = 0
    scales, offsets = np.asarray(header.scales), np.asarray(header.offsets)
    for chunk in iter_chunks(path, chunk_size, check_bounds=False):
        m = len(chunk)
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
    _check_bounds(path, header, lo, hi)
    return Tile(path=path, xyz=xyz, classification=cls, header=header)


def _grow(a: np.ndarray, rows: int) -> np.ndarray:
    out = np.empty((rows, *a.shape[1:]), dtype=a.dtype)
    out[: len(a)] = a
    return out


def _lookup_vlr() -> ClassificationLookupVlr:
    vlr = ClassificationLookupVlr()
    for c in classes.CLASSES[1:]:
        vlr[c.las_code] = c.name[:15]
    return vlr


def _replace_lookup(header: laspy.LasHeader) -> None:
    header.vlrs[:] = [v for v in header.vlrs if not isinstance(v, ClassificationLookupVlr)]
    header.vlrs.append(_lookup_vlr())


def _writer(tmp: Path, header: laspy.LasHeader, dst: Path) -> laspy.LasWriter:
    compress = dst.suffix.lower() == ".laz"
    try:
        return laspy.open(tmp, mode="w", header=header, do_compress=compress)
    except laspy.errors.LaspyException as exc:
        raise OutputError(f"{dst}: cannot write ({exc})") from None


def write_points(
    path: Path | str,
    xyz: np.ndarray,
    *,
    classification: np.ndarray | None = None,
    intensity: np.ndarray | None = None,
    return_number: np.ndarray | None = None,
    number_of_returns: np.ndarray | None = None,
    gps_time: np.ndarray | None = None,
    scan_angle: np.ndarray | None = None,
    point_source_id: np.ndarray | None = None,
    extra: dict[str, np.ndarray] | None = None,
    crs_wkt: str | None = None,
    point_format: int = 6,
    scale: float = 0.001,
    creation_date: datetime.date | None = None,
) -> None:
    """Write a new LAS 1.4 / LAZ file from arrays (float64 xyz in the projected CRS), atomically.

    ``scan_angle`` is in degrees. ``extra`` names extra dimensions, stored with their dtypes.
    ``creation_date`` pins the header date (default: today), for byte-identical reruns.
    """
    path = Path(path)
    xyz = np.asarray(xyz, dtype=np.float64)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise ValueError(f"xyz must be (N, 3), got {xyz.shape}")
    if len(xyz) and not np.all(np.isfinite(xyz)):
        raise ValueError("xyz contains NaN or infinite coordinates")
    header = laspy.LasHeader(point_format=point_format, version="1.4")
    if creation_date is not None:
        header.creation_date = creation_date
    header.scales = np.full(3, scale)
    header.offsets = np.floor(xyz.min(axis=0)) if len(xyz) else np.zeros(3)
    if extra:
        header.add_extra_dims(
            [laspy.ExtraBytesParams(k, np.asarray(v).dtype) for k, v in extra.items()]
        )
    if crs_wkt:
        import pyproj

        header.add_crs(pyproj.CRS.from_wkt(crs_wkt))
    _replace_lookup(header)
    rec = laspy.ScaleAwarePointRecord.zeros(len(xyz), header=header)
    rec.x, rec.y, rec.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    fields = {
        "classification": classification,
        "intensity": intensity,
        "return_number": return_number,
        "number_of_returns": number_of_returns,
        "gps_time": gps_time,
        "point_source_id": point_source_id,
    }
    for name, values in fields.items():
        if values is not None:
            rec[name] = values
    if scan_angle is not None:
        rec["scan_angle"] = np.round(np.asarray(scan_angle) / _SCAN_ANGLE_UNIT).astype(np.int16)
    for name, values in (extra or {}).items():
        rec[name] = values
    with atomic_path(path) as tmp, _writer(tmp, header, path) as w:
        w.write_points(rec)


def _output_header(src: laspy.LasHeader, with_probs: bool) -> laspy.LasHeader:
    fmt = PointFormat(OUTPUT_FORMAT[src.point_format.id])
    keep = [d for d in src.point_format.extra_dimensions if d.name not in PRED_DIMS]
    fmt.dimensions.extend(keep)
    header = copy.deepcopy(src)
    header.set_version_and_point_format(laspy.header.Version(1, 4), fmt)
    header.vlrs[:] = [v for v in header.vlrs if type(v).__name__ != "ExtraBytesVlr"]
    header._sync_extra_bytes_vlr()
    if with_probs:
        header.add_extra_dims([laspy.ExtraBytesParams(n, np.float32) for n in PRED_DIMS])
    if any(type(v).__name__ == "WktCoordinateSystemVlr" for v in header.vlrs):
        header.global_encoding.wkt = True
    _replace_lookup(header)
    return header


def _convert(chunk, fmt: PointFormat, legacy: bool) -> PackedPointRecord:
    """The chunk's points in the output format.

    When the output layout starts with the input layout (same base format, extra dimensions
    appended), the records are copied as raw bytes; otherwise field by field.
    """
    if legacy:
        return PackedPointRecord.from_point_record(chunk, fmt)
    rec = PackedPointRecord.zeros(len(chunk), fmt)
    src, dst = chunk.array, rec.array
    k = len(src.dtype.names)
    if src.dtype.descr == dst.dtype.descr[:k]:
        width = src.dtype.itemsize
        dst.view(np.uint8).reshape(len(dst), -1)[:, :width] = src.view(np.uint8).reshape(
            len(src), -1
        )
        return rec
    for name in src.dtype.names:
        if name in dst.dtype.names:
            dst[name] = src[name]
    return rec


def _entropy(probs: np.ndarray) -> np.ndarray:
    p = np.clip(np.asarray(probs, dtype=np.float64), 1e-12, 1.0)
    return (-(p * np.log(p)).sum(axis=1)).astype(np.float32)


def entropy(probs: np.ndarray) -> np.ndarray:
    """Shannon entropy (nats) of per-point class probabilities (N, K).

    Rows made of 0s and 1s only (most points of a rule-based prediction) look their value up in
    a table of the 2^K such rows, computed the same way; the other rows are computed in full.
    """
    p = np.asarray(probs)
    if p.ndim != 2 or p.shape[1] > 12:
        return _entropy(p)
    code, pure = np.zeros(len(p), np.intp), np.ones(len(p), bool)
    for k in range(p.shape[1]):
        zero = p[:, k] <= 0
        pure &= zero | (p[:, k] >= 1)
        code |= zero.astype(np.intp) << k
    bits = (np.arange(1 << p.shape[1])[:, None] >> np.arange(p.shape[1])) & 1
    out = _entropy(bits == 0)[code]
    mixed = np.flatnonzero(~pure)
    out[mixed] = _entropy(p[mixed])
    return out


def write_prediction(
    src: Path | str,
    dst: Path | str,
    indices: np.ndarray,
    probs: np.ndarray | None = None,
    chunk_size: int = DEFAULT_CHUNK,
) -> None:
    """Copy ``src`` to ``dst`` with predicted classes, streaming, atomically.

    Every point stays, in order, with every dimension of the input. Railway classes get their
    LAS code; "other" keeps its input code (a stale railway code becomes 1). ``probs`` (N, K)
    adds float32 ``prob_<class>`` and ``entropy`` extra dimensions.
    """
    src, dst = Path(src), Path(dst)
    check_not_same(src, dst)
    in_header = read_header(src)
    n = in_header.point_count
    indices = np.asarray(indices)
    if indices.shape != (n,):
        raise ValueError(f"{src}: {n} points but {indices.shape} predictions")
    if probs is not None and probs.shape != (n, classes.NUM_CLASSES):
        raise ValueError(f"{src}: probabilities must be ({n}, {classes.NUM_CLASSES})")
    header = _output_header(in_header, probs is not None)
    legacy = in_header.point_format.id < 6
    i = 0
    with atomic_path(dst) as tmp, _writer(tmp, header, dst) as writer:
        for chunk in iter_chunks(src, chunk_size, check_bounds=False):
            m = len(chunk)
            rec = _convert(chunk, header.point_format, legacy)
            if legacy:
                angle = np.asarray(chunk["scan_angle_rank"], dtype=np.float64)
                rec["scan_angle"] = np.round(angle / _SCAN_ANGLE_UNIT).astype(np.int16)
            rec["classification"] = classes.indices_to_codes(
                indices[i : i + m], np.asarray(chunk.classification)
            )
            if probs is not None:
                p = probs[i : i + m]
                for k, name in enumerate(PRED_DIMS[:-1]):
                    rec[name] = p[:, k]  # cast to the float32 dimension on assignment
                rec["entropy"] = entropy(p)
            writer.write_points(rec)
            i += m
        # the writer grew its bounds over exactly the input's points: check them once here
        _check_bounds(
            src, in_header, np.asarray(writer.header.mins), np.asarray(writer.header.maxs)
        )
        if in_header.evlrs:
            writer.write_evlrs(in_header.evlrs)
