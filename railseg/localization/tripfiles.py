"""Readers of a trip folder's text files: ``gnss.csv``, ``times.txt`` and ``poses.txt``, the
only ones in railseg (:mod:`~railseg.localization.trip_io`, the ground truth and the landmark
map all read through them).

Layouts in docs/architecture.md ("File formats"). Every problem is a one-line InputError.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railseg.errors import InputError, os_problem
from railseg.localization.frame import Frame

GNSS_COLUMNS = ("t", "lat", "lon", "alt", "std_m")


@dataclass
class GnssFixes:
    """GNSS fixes in the local frame, in time order."""

    t: np.ndarray  # (F,) s
    xy: np.ndarray  # (F, 2) local
    z: np.ndarray  # (F,) local up
    std: np.ndarray  # (F,) reported horizontal std (m)
    source: str = "gnss.csv"


def _read_text(path: Path, what: str) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(path, f"{what} not found") from None
    except UnicodeDecodeError:
        raise InputError(path, f"{what} is not a text file") from None
    except OSError as exc:
        raise InputError(path, f"cannot read the {what} ({os_problem(exc)})") from None


def _numbers(path: Path, rows: list[str], width: int, what: str) -> np.ndarray:
    try:
        vals = [[float(v) for v in r.replace(",", " ").split()] for r in rows]
    except ValueError:
        raise InputError(path, f"{what} holds a value that is not a number") from None
    bad = [i for i, v in enumerate(vals) if len(v) != width]
    if bad:
        raise InputError(path, f"line {bad[0] + 1} of the {what} has not {width} values")
    return np.asarray(vals, np.float64).reshape(-1, width)


def read_gnss(path: Path | str, frame: Frame) -> GnssFixes:
    """``gnss.csv`` (header ``t,lat,lon,alt,std_m``), projected into ``frame``: the one reader
    of GNSS files (trips, replay, ground truth). Rows with NaN are outages and are left out;
    a file without any fix, a bad header or row, unordered times or a latitude / longitude
    out of range is a one-line InputError naming the line."""
    path = Path(path)
    lines = [(i, ln) for i, ln in enumerate(_read_text(path, "GNSS file").splitlines(), 1)
             if ln.strip()]  # fmt: skip
    if not lines or tuple(c.strip() for c in lines[0][1].split(",")) != GNSS_COLUMNS:
        raise InputError(path, f"GNSS file needs the header {','.join(GNSS_COLUMNS)}")
    rows = []
    for i, ln in lines[1:]:
        try:
            row = [float(v) for v in ln.split(",")]
        except ValueError:
            raise InputError(path, f"line {i} of the GNSS file holds a value that is not a "
                             "number") from None  # fmt: skip
        if len(row) != 5:
            raise InputError(path, f"line {i} of the GNSS file has {len(row)} values, not 5")
        rows.append(row)
    a = np.asarray(rows, np.float64).reshape(-1, 5)
    line = np.array([i for i, _ in lines[1:]], np.int64)
    fix = np.isfinite(a).all(axis=1)
    a, line = a[fix], line[fix]
    if not len(a):
        raise InputError(path, "no GNSS fix at all (every row is empty or an outage)")
    bad = np.flatnonzero(np.diff(a[:, 0]) <= 0)
    if len(bad):
        raise InputError(path, f"GNSS times are not strictly increasing at line {line[bad[0] + 1]}")
    bad = np.flatnonzero((np.abs(a[:, 1]) > 90) | (np.abs(a[:, 2]) > 180) | (a[:, 4] < 0))
    if len(bad):
        raise InputError(path, f"line {line[bad[0]]} of the GNSS file: latitude, longitude or "
                         "std_m out of range")  # fmt: skip
    xy = frame.to_local(a[:, 2], a[:, 1])
    return GnssFixes(a[:, 0], xy, a[:, 3] - frame.origin[2], a[:, 4], str(path))


def read_times(path: Path | str) -> np.ndarray:
    """``times.txt``: one time (s) per scan, strictly increasing."""
    path = Path(path)
    lines = [ln for ln in _read_text(path, "times file").splitlines() if ln.strip()]
    t = _numbers(path, lines, 1, "times file")[:, 0]
    if not len(t):
        raise InputError(path, "times file is empty")
    if not np.isfinite(t).all():
        raise InputError(path, "times file holds NaN or infinite times")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if len(bad):
        i = int(bad[0])
        raise InputError(path, f"scan times not strictly increasing at line {i + 2} ({t[i + 1]!r})")
    return t


def read_poses(path: Path | str) -> np.ndarray:
    """``poses.txt``: KITTI 3x4 sensor-to-local poses, (N, 3, 4)."""
    path = Path(path)
    lines = [ln for ln in _read_text(path, "poses file").splitlines() if ln.strip()]
    p = _numbers(path, lines, 12, "poses file")
    if not np.isfinite(p).all():
        raise InputError(path, "poses file holds NaN or infinite values")
    return p.reshape(-1, 3, 4)
