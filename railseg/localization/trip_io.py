"""Read a trip folder in the layout of docs/architecture.md ("File formats", Trips).

Any folder in that layout is accepted, not only synthetic ones: ``velodyne/*.bin`` (float32
x, y, z, intensity; the size must be a multiple of 16 bytes), ``times.txt`` (one time per scan,
strictly increasing), optional ``poses.txt`` (KITTI 3x4 sensor-to-local), ``gnss.csv``
(``t,lat,lon,alt,std_m``, projected into the local frame), ``frame.json`` and ``map.osm``.
:func:`read_trip` checks everything but the scans' points before the first scan is used; a
problem is a one-line :class:`~railseg.errors.InputError` naming the file. Scans with zero
points are allowed: :meth:`Trip.scan` returns an empty array and the replay counts them. The
readers of ``gnss.csv``, ``times.txt`` and ``poses.txt`` here are the only ones in railseg (the
ground truth and the landmark map read through them too).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railseg.errors import InputError, os_problem
from railseg.localization.frame import Frame, read_frame
from railseg.scans.labels import read_bin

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
    lines = [
        (i, ln) for i, ln in enumerate(_read_text(path, "GNSS file").splitlines(), 1) if ln.strip()
    ]
    if not lines or tuple(c.strip() for c in lines[0][1].split(",")) != GNSS_COLUMNS:
        raise InputError(path, f"GNSS file needs the header {','.join(GNSS_COLUMNS)}")
    rows = []
    for i, ln in lines[1:]:
        try:
            row = [float(v) for v in ln.split(",")]
        except ValueError:
            raise InputError(
                path, f"line {i} of the GNSS file holds a value that is not a number"
            ) from None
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
        raise InputError(
            path, f"line {line[bad[0]]} of the GNSS file: latitude, longitude or std_m out of range"
        )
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
        raise InputError(path, f"scan times not strictly increasing at line {i + 2} ({t[i + 1]:g})")
    return t


def read_poses(path: Path | str) -> np.ndarray:
    """``poses.txt``: KITTI 3x4 sensor-to-local poses, (N, 3, 4)."""
    path = Path(path)
    lines = [ln for ln in _read_text(path, "poses file").splitlines() if ln.strip()]
    p = _numbers(path, lines, 12, "poses file")
    if not np.isfinite(p).all():
        raise InputError(path, "poses file holds NaN or infinite values")
    return p.reshape(-1, 3, 4)


@dataclass
class Trip:
    """A checked trip folder; scans are read lazily."""

    root: Path
    scans: list[Path]
    times: np.ndarray  # (S,) float64
    poses: np.ndarray | None  # (S, 4, 4) sensor-to-local, or None without poses.txt
    gnss: GnssFixes  # in the local frame of frame.json
    frame: Frame
    map_path: Path

    def __len__(self) -> int:
        return len(self.scans)

    def scan(self, k: int) -> np.ndarray:
        """Scan ``k`` as float32 (N, 4); (0, 4) for a zero-point scan. NaN or infinite
        coordinates are an InputError naming the scan, as in ``segment-scans``."""
        return read_bin(self.scans[k])

    def empty_scans(self) -> int:
        """How many scans hold zero points."""
        return sum(p.stat().st_size == 0 for p in self.scans)


def scan_files(root: Path) -> list[Path]:
    """The scans of a trip folder (``velodyne/*.bin``, sorted), each of a whole number of
    points; an InputError when there are none."""
    vel = root / "velodyne"
    if not vel.is_dir():
        raise InputError(vel, "no scans: the trip has no velodyne/ folder")
    scans = sorted(vel.glob("*.bin"))
    if not scans:
        raise InputError(vel, "no scans (*.bin) in velodyne/")
    for p in scans:
        size = p.stat().st_size
        if size % 16:
            raise InputError(p, f"size {size} bytes is not a multiple of 16 (float32 x,y,z,i)")
    return scans


def scan_times(path: Path, n: int) -> np.ndarray:
    """``times.txt`` (:func:`read_times`), one time for each of the ``n`` scans."""
    if not path.is_file():
        raise InputError(path, "times.txt is missing")
    t = read_times(path)
    if len(t) != n:
        raise InputError(path, f"{len(t)} times for {n} scans in velodyne/")
    return t


def scan_poses(path: Path, n: int) -> np.ndarray | None:
    """``poses.txt`` as (n, 4, 4), one pose per scan; None when the file is absent."""
    if not path.is_file():
        return None
    rows = read_poses(path)
    if len(rows) != n:
        raise InputError(path, f"{len(rows)} poses for {n} scans")
    out = np.tile(np.eye(4), (n, 1, 1))
    out[:, :3, :] = rows
    return out


def read_trip(root: Path | str, map_path: Path | str | None = None) -> Trip:
    """Check and index a trip folder (module docstring); ``map_path`` overrides map.osm."""
    root = Path(root)
    if not root.is_dir():
        raise InputError(root, "trip folder not found")
    scans = scan_files(root)
    times = scan_times(root / "times.txt", len(scans))
    poses = scan_poses(root / "poses.txt", len(scans))
    frame_path = root / "frame.json"
    if not frame_path.is_file():
        raise InputError(frame_path, "frame.json is missing (CRS and origin of the local frame)")
    frame = read_frame(frame_path)
    gnss = read_gnss(root / "gnss.csv", frame)  # the filter starts from the first fix
    mp = Path(map_path) if map_path is not None else root / "map.osm"
    if not mp.is_file():
        raise InputError(mp, "map not found")
    if mp.stat().st_size == 0:
        raise InputError(mp, "map is empty")
    return Trip(root, scans, times, poses, gnss, frame, mp)
