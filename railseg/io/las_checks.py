"""Validation of LAS/LAZ files: one-line :class:`~railseg.errors.InputError` for every fault.

The header's layout fields are checked against the file size before laspy parses them, so a
corrupt count cannot make the parser loop or allocate without bound.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import BinaryIO

import laspy
import numpy as np

from railseg.errors import InputError


def reraise_fatal(exc: BaseException) -> None:
    """Let interrupts and exits through; everything else from a parser is the file's fault."""
    if isinstance(exc, KeyboardInterrupt | SystemExit | GeneratorExit | MemoryError):
        raise exc


def describe(exc: BaseException) -> str:
    """One line on why a parser failed."""
    text = str(exc).strip().splitlines()
    msg = text[0] if text else type(exc).__name__
    if "multiple of element size" in msg or "buffer is smaller" in msg:
        return "file is truncated (fewer point records than the header says)"
    return f"not a readable LAS/LAZ file ({msg})"


def _check_header(path: Path, header: laspy.LasHeader, size: int) -> None:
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


def _precheck(path: Path, f: BinaryIO, size: int) -> None:
    """Check the header's own layout fields against the file size before laspy parses them.

    A corrupt count of VLRs or EVLRs would otherwise make the parser loop for a very long time.
    """
    head = f.read(375)
    f.seek(0)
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


def open_input(path: Path) -> BinaryIO:
    """Open an input file for reading; a missing, unreadable or non-regular file is an
    :class:`InputError`."""
    try:
        f = open(path, "rb")  # noqa: SIM115 - handed to the caller
    except FileNotFoundError:
        raise InputError(path, "no such file") from None
    except IsADirectoryError:
        raise InputError(path, "not a file (a directory)") from None
    except PermissionError:
        raise InputError(path, "not readable (permission denied)") from None
    except OSError as exc:
        raise InputError(path, f"cannot open ({exc.strerror or exc})") from None
    if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
        f.close()
        raise InputError(path, "not a file")
    return f


def open_checked(path: Path) -> laspy.LasReader:
    """Open, check and parse the header of a LAS/LAZ file: one open of the file."""
    f = open_input(path)
    try:
        size = os.fstat(f.fileno()).st_size
        _precheck(path, f, size)
    except OSError as exc:
        f.close()
        raise InputError(path, f"read failed ({exc.strerror or exc})") from None
    except BaseException:
        f.close()
        raise
    try:
        reader = laspy.open(f, closefd=True)
    except laspy.errors.LaspyException as exc:
        f.close()
        if "backend" in str(exc).lower():
            raise InputError(
                path, "LAZ file but no LAZ backend: pip install 'laspy[lazrs]'"
            ) from None
        raise InputError(path, describe(exc)) from None
    except BaseException as exc:  # noqa: BLE001 - any parse failure is the file's fault
        f.close()
        reraise_fatal(exc)
        if isinstance(exc, OSError):
            raise InputError(path, f"read failed ({exc.strerror or exc})") from None
        raise InputError(path, describe(exc)) from None
    try:
        _check_header(path, reader.header, size)
        if reader.header.are_points_compressed and not laspy.LazBackend.detect_available():
            raise InputError(path, "LAZ file but no LAZ backend: pip install 'laspy[lazrs]'")
    except BaseException:
        reader.close()
        raise
    return reader


def check_bounds(path: Path, header: laspy.LasHeader, lo: np.ndarray, hi: np.ndarray) -> None:
    """Refuse data outside the header's bounds (beyond two scale steps)."""
    tol = 2 * np.asarray(header.scales) + 1e-3
    if np.any(lo < np.asarray(header.mins) - tol) or np.any(hi > np.asarray(header.maxs) + tol):
        hmin, hmax = np.round(header.mins, 3).tolist(), np.round(header.maxs, 3).tolist()
        dmin, dmax = np.round(lo, 3).tolist(), np.round(hi, 3).tolist()
        raise InputError(path, f"header bounds {hmin}..{hmax} disagree with data {dmin}..{dmax}")


def raw_bounds(header: laspy.LasHeader, array: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scaled min/max of the raw X, Y, Z integers."""
    scales, offsets = np.asarray(header.scales), np.asarray(header.offsets)
    lo = np.array([array[k].min() for k in "XYZ"]) * scales + offsets
    hi = np.array([array[k].max() for k in "XYZ"]) * scales + offsets
    return lo, hi
