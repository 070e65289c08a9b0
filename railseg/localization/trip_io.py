"""Read a trip folder in the layout of docs/architecture.md ("File formats", Trips).

Any folder in that layout is accepted, not only synthetic ones: ``velodyne/*.bin`` (float32
x, y, z, intensity; the size must be a multiple of 16 bytes), ``times.txt`` (one time per scan,
strictly increasing), optional ``labels/`` and ``poses.txt`` (KITTI 3x4 sensor-to-local),
``gnss.csv`` (``t,lat,lon,alt,std_m``), ``frame.json`` and ``map.osm``. Everything is checked
before the first scan is used; a problem is an :class:`~railseg.errors.InputError` naming the
file. Scans with zero points are allowed: :meth:`Trip.scan` returns an empty array and the
replay counts and skips them.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railseg.errors import InputError
from railseg.localization.tripfiles import read_poses, read_times

GNSS_COLUMNS = ("t", "lat", "lon", "alt", "std_m")


@dataclass
class Gnss:
    """GNSS fixes as read (degrees, metres); rows missing in outages are simply absent."""

    t: np.ndarray  # (G,) seconds, same clock as times.txt
    lat: np.ndarray
    lon: np.ndarray
    alt: np.ndarray
    std: np.ndarray  # (G,) reported horizontal std (m)


@dataclass
class Trip:
    """A checked trip folder; scans are read lazily."""

    root: Path
    scans: list[Path]
    times: np.ndarray  # (S,) float64
    poses: np.ndarray | None  # (S, 4, 4) sensor-to-local, or None without poses.txt
    gnss: Gnss
    frame_path: Path
    map_path: Path | None
    labels: list[Path] | None

    def __len__(self) -> int:
        return len(self.scans)

    def scan(self, k: int) -> np.ndarray:
        """Scan ``k`` as float32 (N, 4); (0, 4) for a zero-point scan."""
        try:
            return np.fromfile(self.scans[k], dtype=np.float32).reshape(-1, 4)
        except OSError as exc:
            raise InputError(self.scans[k], f"cannot read scan ({exc.strerror})") from None

    def empty_scans(self) -> int:
        """How many scans hold zero points."""
        return sum(p.stat().st_size == 0 for p in self.scans)


def _scans(root: Path) -> list[Path]:
    vel = root / "velodyne"
    if not vel.is_dir():
        raise InputError(vel, "no velodyne/ folder of scans in the trip")
    scans = sorted(vel.glob("*.bin"))
    if not scans:
        raise InputError(vel, "no scans (*.bin) in velodyne/")
    for p in scans:
        size = p.stat().st_size
        if size % 16:
            raise InputError(p, f"size {size} bytes is not a multiple of 16 (float32 x,y,z,i)")
    return scans


def _times(path: Path, n: int) -> np.ndarray:
    if not path.is_file():
        raise InputError(path, "times.txt is missing")
    t = read_times(path)
    if len(t) != n:
        raise InputError(path, f"{len(t)} times for {n} scans in velodyne/")
    return t


def _poses(path: Path, n: int) -> np.ndarray | None:
    if not path.is_file():
        return None
    rows = read_poses(path)
    if len(rows) != n:
        raise InputError(path, f"{len(rows)} poses for {n} scans")
    out = np.tile(np.eye(4), (n, 1, 1))
    out[:, :3, :] = rows
    return out


def read_gnss(path: Path) -> Gnss:
    """``gnss.csv`` with columns ``t,lat,lon,alt,std_m``; at least one fix."""
    if not path.is_file():
        raise InputError(path, "gnss.csv is missing (the filter starts from the first fix)")
    try:
        with path.open(newline="") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, f"cannot read ({exc})") from None
    if not rows or tuple(c.strip() for c in rows[0]) != GNSS_COLUMNS:
        raise InputError(path, f"header must be {','.join(GNSS_COLUMNS)}")
    body = [r for r in rows[1:] if r]
    if not body:
        raise InputError(path, "no GNSS fix at all")
    try:
        arr = np.array(body, dtype=np.float64)
    except ValueError:
        raise InputError(path, "a row is not 5 numbers") from None
    if arr.ndim != 2 or arr.shape[1] != 5 or not np.isfinite(arr).all():
        raise InputError(path, "a row is not 5 finite numbers")
    if np.any(np.diff(arr[:, 0]) <= 0):
        raise InputError(path, "fix times not strictly increasing")
    return Gnss(*(arr[:, i] for i in range(5)))


def read_trip(root: Path | str, map_path: Path | str | None = None) -> Trip:
    """Check and index a trip folder (module docstring); ``map_path`` overrides map.osm."""
    root = Path(root)
    if not root.is_dir():
        raise InputError(root, "trip folder not found")
    scans = _scans(root)
    times = _times(root / "times.txt", len(scans))
    poses = _poses(root / "poses.txt", len(scans))
    gnss = read_gnss(root / "gnss.csv")
    frame = root / "frame.json"
    if not frame.is_file():
        raise InputError(frame, "frame.json is missing (CRS and origin of the local frame)")
    mp = Path(map_path) if map_path is not None else root / "map.osm"
    if not mp.is_file():
        raise InputError(mp, "map not found")
    if mp.stat().st_size == 0:
        raise InputError(mp, "map is empty")
    lab_dir = root / "labels"
    labels = sorted(lab_dir.glob("*.label")) if lab_dir.is_dir() else None
    if labels is not None and len(labels) != len(scans):
        labels = None  # labels are optional and never used by the filter
    return Trip(root, scans, times, poses, gnss, frame, mp, labels)
