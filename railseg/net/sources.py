"""Training clouds read from files: ALS tiles and SemanticKITTI scans.

Each file is read once into a :class:`Cloud` (local float32 xyz, intensity, returns, training
labels and per-point weights). Truth comes from the LAS code through
:func:`railseg.classes.codes_to_indices` with ``truth=True`` (code 0 → ignore): the
classification of ``tile_NNN.laz`` from ``python -m synthetic als``, or the low 16 bits of a
trip's ``labels/NNNNNN.label``. Pseudo-labels from the classical teacher are added in
:mod:`railseg.net.data` (the one network module allowed to import ``railseg.classical``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railseg.classes import IGNORE_INDEX, codes_to_indices
from railseg.errors import InputError
from railseg.io.las import read_tile


@dataclass
class Cloud:
    """One tile or scan ready for cropping: every array has one row per point."""

    name: str
    xyz: np.ndarray  # float32 (N, 3) local coordinates (tile origin or sensor frame)
    intensity: np.ndarray  # float32 (N,): LAS counts / 65535, scan intensities as stored
    return_number: np.ndarray | None  # uint8 (N,); None where the format has none (scans)
    number_of_returns: np.ndarray | None  # uint8 (N,)
    labels: np.ndarray  # uint8 (N,) training indices, IGNORE_INDEX = skip
    weights: np.ndarray  # float32 (N,) per-point loss weight

    def __len__(self) -> int:
        return len(self.xyz)

    def take(self, idx: np.ndarray) -> Cloud:
        """The points ``idx`` (in that order), every array kept aligned."""
        rn, nr = self.return_number, self.number_of_returns
        return Cloud(
            self.name,
            self.xyz[idx],
            self.intensity[idx],
            None if rn is None else rn[idx],
            None if nr is None else nr[idx],
            self.labels[idx],
            self.weights[idx],
        )


def list_tiles(folder: Path | str, truth: bool) -> list[Path]:
    """LAS/LAZ files of a folder, sorted. With ``truth``, the synthetic truth tiles only
    (``*_input`` copies skipped); without, every tile except a truth tile whose ``_input``
    copy is there (the teacher then sees what a user's file would hold)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(folder, "not a folder of tiles")
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".las", ".laz"))
    if truth:
        return [p for p in files if not p.stem.endswith("_input")]
    stems = {p.stem for p in files}
    return [p for p in files if f"{p.stem}_input" not in stems]


def list_scans(folder: Path | str) -> list[Path]:
    """``velodyne/*.bin`` scans of a trip folder, or of every trip folder in ``folder``
    (its sub-folders with a ``velodyne/``, in name order), sorted."""
    folder = Path(folder)
    vel = folder / "velodyne"
    if vel.is_dir():
        return sorted(vel.glob("*.bin"))
    subs = folder.iterdir() if folder.is_dir() else iter(())
    trips = sorted(p for p in subs if (p / "velodyne").is_dir())
    if not trips:
        raise InputError(folder, "not a trip folder (no velodyne/) nor a folder of trips")
    return [scan for trip in trips for scan in sorted((trip / "velodyne").glob("*.bin"))]


def read_als(path: Path | str) -> tuple[Cloud, np.ndarray]:
    """A tile's points (labels "other", weights 1) and its LAS classification codes."""
    path = Path(path)
    tile = read_tile(path, keep_records=True)
    recs = tile.records or []

    def col(name: str, dtype: type) -> np.ndarray:
        return np.concatenate([np.asarray(r[name]) for r in recs]).astype(dtype)

    n = len(tile)
    cloud = Cloud(
        path.name,
        tile.local_xyz(),
        col("intensity", np.float32) / np.float32(65535.0),
        col("return_number", np.uint8),
        col("number_of_returns", np.uint8),
        np.zeros(n, np.uint8),
        np.ones(n, np.float32),
    )
    return cloud, tile.classification


def read_als_truth(path: Path | str) -> Cloud:
    """An ALS tile whose classification is truth (code 0 → ignore)."""
    cloud, codes = read_als(path)
    cloud.labels = codes_to_indices(codes, truth=True)
    return cloud


def confidence_labels(
    indices: np.ndarray, probs: np.ndarray, min_confidence: float
) -> tuple[np.ndarray, np.ndarray]:
    """Labels and weights from a teacher: the weight is the probability of the assigned class,
    and points below ``min_confidence`` get the ignore label (and weight 0)."""
    idx = np.asarray(indices, np.intp)
    conf = np.asarray(probs, np.float32)[np.arange(len(idx)), idx]
    low = conf < min_confidence
    labels = np.where(low, IGNORE_INDEX, idx).astype(np.uint8)
    return labels, np.where(low, 0.0, conf).astype(np.float32)


def read_scan(path: Path | str) -> Cloud:
    """A ``velodyne/*.bin`` scan (float32 x, y, z, intensity; labels "other", weights 1)."""
    path = Path(path)
    raw = np.fromfile(path, dtype=np.float32)
    if raw.size == 0:
        raise InputError(path, "scan has zero points")
    if raw.size % 4:
        raise InputError(path, f"not a float32 x, y, z, intensity scan ({raw.size} values)")
    pts = raw.reshape(-1, 4)
    if not np.isfinite(pts).all():
        raise InputError(path, "scan has NaN or infinite values")
    n = len(pts)
    return Cloud(
        path.stem,
        pts[:, :3].copy(),
        pts[:, 3].copy(),
        None,
        None,
        np.zeros(n, np.uint8),
        np.ones(n, np.float32),
    )


def read_scan_truth(path: Path | str) -> Cloud:
    """A scan and its ``../labels/NNNNNN.label`` truth (code 0 → ignore)."""
    path = Path(path)
    cloud = read_scan(path)
    lab_path = path.parent.parent / "labels" / f"{path.stem}.label"
    if not lab_path.is_file():
        raise InputError(lab_path, "missing label file of a truth scan")
    lab = np.fromfile(lab_path, dtype=np.uint32)
    if len(lab) != len(cloud):
        raise InputError(lab_path, f"{len(lab)} labels for {len(cloud)} points")
    cloud.labels = codes_to_indices(lab & 0xFFFF, truth=True)
    return cloud
