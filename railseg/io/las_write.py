"""Writing LAS 1.4 / LAZ (point format >= 6) atomically, every input point and dimension kept."""

from __future__ import annotations

import copy
import datetime
from pathlib import Path

import laspy
import numpy as np
from laspy.point.format import PointFormat
from laspy.point.record import PackedPointRecord
from laspy.vlrs.known import ClassificationLookupVlr
from laspy.vlrs.vlrlist import VLRList

from railseg import classes
from railseg.errors import OutputError
from railseg.io.atomic import atomic_path, check_not_same, check_output_path
from railseg.io.las_checks import check_bounds
from railseg.io.las_read import DEFAULT_CHUNK, Tile, iter_chunks, read_header
from railseg.io.paths import check_output_name

#: Point format written for each input format: 0/1 become 6, 2/3 become 7, 4/5 become 9/10.
OUTPUT_FORMAT = {0: 6, 1: 6, 2: 7, 3: 7, 4: 9, 5: 10, 6: 6, 7: 7, 8: 8, 9: 9, 10: 10}
PRED_DIMS = tuple(f"prob_{n}" for n in classes.NAMES) + ("entropy",)
_SCAN_ANGLE_UNIT = 0.006  # degrees per unit of the LAS 1.4 scan_angle field


def _lookup_vlr() -> ClassificationLookupVlr:
    vlr = ClassificationLookupVlr()
    for c in classes.CLASSES[1:]:
        vlr[c.las_code] = c.name[:15]
    return vlr


def _replace_lookup(header: laspy.LasHeader) -> None:
    header.vlrs[:] = [v for v in header.vlrs if not isinstance(v, ClassificationLookupVlr)]
    header.vlrs.append(_lookup_vlr())


def _kept_vlrs(vlrs: list) -> VLRList:
    """The (E)VLRs to copy: all but COPC's (the output is plain LAZ, and laspy cannot
    serialise them)."""
    return VLRList(v for v in vlrs if getattr(v, "user_id", "") != "copc")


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
    check_output_name(path)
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
    header.vlrs[:] = [v for v in _kept_vlrs(header.vlrs) if type(v).__name__ != "ExtraBytesVlr"]
    header._sync_extra_bytes_vlr()
    if with_probs:
        header.add_extra_dims([laspy.ExtraBytesParams(n, np.float32) for n in PRED_DIMS])
    if any(type(v).__name__ == "WktCoordinateSystemVlr" for v in header.vlrs):
        header.global_encoding.wkt = True
    _replace_lookup(header)
    return header


def _convert(chunk: PackedPointRecord, fmt: PointFormat, legacy: bool) -> PackedPointRecord:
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
    tile: Tile | Path | str,
    dst: Path | str,
    indices: np.ndarray,
    probs: np.ndarray | None = None,
    chunk_size: int = DEFAULT_CHUNK,
    records: list[PackedPointRecord] | None = None,
) -> None:
    """Write ``tile``'s points to ``dst`` with predicted classes, atomically.

    Every point stays, in order, with every dimension of the input. Railway classes get their
    LAS code; "other" keeps its input code (a stale railway code becomes 1). ``probs`` (N, K)
    adds float32 ``prob_<class>`` and ``entropy`` extra dimensions.

    A :class:`Tile` read with its records is written without opening its file again; one read
    with ``keep_records=False`` is streamed from its file once more. The older form (a source
    path, optionally with ``records`` from ``read_tile``) still works, for the transition.
    """
    dst = Path(dst)
    if isinstance(tile, Tile):
        src, in_header, chunks = tile.path, tile.header, tile.records
    else:
        src, in_header, chunks = Path(tile), None, records
    check_output_name(dst)
    check_not_same(src, dst)
    check_output_path(dst)
    if in_header is None:
        in_header = read_header(src)
    n = in_header.point_count
    indices = np.asarray(indices)
    if indices.shape != (n,):
        raise ValueError(f"{src}: {n} points but {indices.shape} predictions")
    if probs is not None and probs.shape != (n, classes.NUM_CLASSES):
        raise ValueError(f"{src}: probabilities must be ({n}, {classes.NUM_CLASSES})")
    if chunks is not None and sum(len(r) for r in chunks) != n:
        raise ValueError(f"{src}: the records given do not hold the file's {n} points")
    streamed = chunks is None
    if streamed:
        chunks = iter_chunks(src, chunk_size, check_bounds=False)
    header = _output_header(in_header, probs is not None)
    legacy = in_header.point_format.id < 6
    i = 0
    with atomic_path(dst) as tmp, _writer(tmp, header, dst) as writer:
        for chunk in chunks:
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
        if streamed:  # the writer grew its bounds over exactly the input's points
            mins, maxs = np.asarray(writer.header.mins), np.asarray(writer.header.maxs)
            check_bounds(src, in_header, mins, maxs)
        evlrs = _kept_vlrs(in_header.evlrs or [])
        if evlrs:
            writer.write_evlrs(evlrs)
