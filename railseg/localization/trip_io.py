"""Read a trip folder in the layout of docs/architecture.md ("File formats", Trips).

Any folder in that layout is accepted, not only synthetic ones: ``velodyne/*.bin`` (float32
x, y, z, intensity; the size must be a multiple of 16 bytes), ``times.txt`` (one time per scan,
strictly increasing), optional ``labels/`` and ``poses.txt`` (KITTI 3x4 sensor-to-local),
``gnss.csv`` (``t,lat,lon,alt,std_m``, read by :func:`~railseg.localization.tripfiles.read_gnss`
into the local frame), ``frame.json`` and ``map.osm``. Everything is checked
before the first scan is used; a problem is an :class:`~railseg.errors.InputError` naming the
file. Scans with zero points are allowed: :meth:`Trip.scan` returns an empty array and the
replay counts and skips them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railseg.errors import InputError
from railseg.localization.frame import Frame, read_frame
from railseg.localization.tripfiles import GnssFixes, read_gnss, read_poses, read_times


@dataclass
class Trip:
    """A checked trip folder; scans are read lazily."""

    root: Path
    scans: list[Path]
    times: np.ndarray  # (S,) float64
    poses: np.ndarray | None  # (S, 4, 4) sensor-to-local, or None without poses.txt
    gnss: GnssFixes  # in the local frame of frame.json
    frame: Frame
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


def read_trip(root: Path | str, map_path: Path | str | None = None) -> Trip:
    """Check and index a trip folder (module docstring); ``map_path`` overrides map.osm."""
    root = Path(root)
    if not root.is_dir():
        raise InputError(root, "trip folder not found")
    scans = _scans(root)
    times = _times(root / "times.txt", len(scans))
    poses = _poses(root / "poses.txt", len(scans))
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
    lab_dir = root / "labels"
    labels = sorted(lab_dir.glob("*.label")) if lab_dir.is_dir() else None
    if labels is not None and len(labels) != len(scans):
        labels = None  # labels are optional and never used by the filter
    return Trip(root, scans, times, poses, gnss, frame, frame_path, mp, labels)
