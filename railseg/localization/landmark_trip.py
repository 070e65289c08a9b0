"""A pole landmark map from a mapping run (seed 001, III-A): the semi-automatic method.

Run a pole detector on every scan of a trip, place each foot point in the local frame with the
truth (``poses.txt``) or the GNSS ground truth, cluster the detections and keep clusters seen in
``min_hits`` scans (:mod:`railseg.localization.landmark_map` holds the map files and the
clustering).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from railseg.classical.poles import detect_poles
from railseg.errors import InputError
from railseg.io.atomic_dir import check_outside
from railseg.localization.config import LocalizationConfig
from railseg.localization.frame import Frame, read_frame
from railseg.localization.groundtruth import ground_truth_for_trip
from railseg.localization.landmark_map import (
    LandmarkMapConfig,
    Landmarks,
    cluster_detections,
    write_landmarks,
)
from railseg.localization.railmap import RailMap
from railseg.localization.sweep import column_fraction, resolve_sweep
from railseg.localization.trajectory import poses_to_xyz_yaw
from railseg.localization.trip_io import scan_files, scan_poses, scan_times
from railseg.scans.labels import read_bin, trip_inputs

Detector = Callable[[np.ndarray], np.ndarray]  # scan (N, 4) float32 -> feet (P, 2), sensor frame


def classical_feet(scan: np.ndarray) -> np.ndarray:
    """Foot points (P, 2) of the classical pole detector in the sensor frame."""
    return detect_poles(scan).xy


def _scan_poses(
    trip: Path, source: str, n: int, frame: Frame, loc: LocalizationConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Sensor position (n, 2) and yaw (n,) per scan from the truth or the GNSS ground truth."""
    if source == "truth":
        poses = scan_poses(trip / "poses.txt", n)
        if poses is None:
            raise InputError(trip / "poses.txt", "poses.txt is missing (use --source gnss)")
        xyz, yaw = poses_to_xyz_yaw(poses)
        return xyz[:, :2], yaw
    if source != "gnss":
        raise InputError(trip, f"pose source must be 'truth' or 'gnss' (got {source!r})")
    rail = RailMap.for_trip(trip, None, loc.railmap)
    gt = ground_truth_for_trip(trip, rail, frame, loc.groundtruth)
    return gt.xy, gt.heading


def build_landmarks(
    trip_dir: Path | str,
    out_path: Path | str | None = None,
    source: str = "truth",
    detector: Detector | None = None,
    cfg: LocalizationConfig | None = None,
) -> Landmarks:
    """Map the poles of a trip: detect in every scan, place with ``source`` poses (``truth``
    from poses.txt or ``gnss``), cluster; write ``out_path`` (``.osm`` or ``.csv``) if given."""
    trip, loc = Path(trip_dir), cfg or LocalizationConfig()
    if out_path is not None:  # before anything is read
        check_outside(out_path, trip_inputs(trip), "landmark map", root=trip)
    lm: LandmarkMapConfig = loc.landmark_map
    detector = detector or classical_feet
    scans = scan_files(trip)
    times = scan_times(trip / "times.txt", len(scans))
    frame = read_frame(trip / "frame.json")
    pos, yaw = _scan_poses(trip, source, len(scans), frame, loc)
    step = np.diff(pos, axis=0) / np.diff(times)[:, None]  # velocity (m/s) over each period
    vel = np.vstack([step[:1], step]) if len(step) else np.zeros((1, 2))
    period = float(np.median(np.diff(times))) if len(times) > 1 else 0.0
    sweep = resolve_sweep(lm.sweep_start_deg, lm.sweep_deg, trip)  # the trip's sensor
    found, which = [], []
    for k, path in enumerate(scans):
        feet = np.asarray(detector(read_bin(path)), np.float64).reshape(-1, 2)
        feet = feet[np.hypot(feet[:, 0], feet[:, 1]) <= lm.max_range_m]
        c, s = np.cos(yaw[k]), np.sin(yaw[k])
        world = feet @ np.array([[c, s], [-s, c]]) + pos[k]
        if lm.deskew:  # a column seen before the sweep end: the sensor was behind pos[k]
            frac = column_fraction(feet, *sweep)
            world -= (1.0 - frac)[:, None] * vel[k] * period
        found.append(world)
        which.append(np.full(len(feet), k))
    xy = np.vstack(found) if found else np.zeros((0, 2))
    marks = cluster_detections(xy, np.concatenate(which), lm.cluster_m, lm.min_hits)
    if out_path is not None:
        write_landmarks(out_path, marks.xy, frame)
    return marks
