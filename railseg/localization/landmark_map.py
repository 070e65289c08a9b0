"""The pole landmark map: from OSM masts, a surveyed CSV, or a mapping run (seed 001, III-A).

The semi-automatic method: run a pole detector on every scan of a trip, place each foot point
in the local frame with the truth (``poses.txt``) or the GNSS ground truth, cluster the
detections and keep clusters seen in ``min_hits`` scans. Maps are written as OSM nodes tagged
``power=catenary_mast`` or as a CSV of local ``x,y``; see docs/architecture.md ("Maps").
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from railseg.classical.poles import detect_poles, read_scan
from railseg.errors import InputError
from railseg.localization.config import LandmarkMapConfig, LocalizationConfig
from railseg.localization.frame import Frame, read_frame
from railseg.localization.groundtruth import ground_truth_for_trip
from railseg.localization.osm import read_osm
from railseg.localization.railmap import RailMap
from railseg.localization.sweep import column_fraction, resolve_sweep
from railseg.localization.tripfiles import read_poses, read_times

Detector = Callable[[np.ndarray], np.ndarray]  # scan (N, 4) float32 -> feet (P, 2), sensor frame


@dataclass
class Landmarks:
    """Mapped poles (P, 2) local xy and the number of scans that saw each."""

    xy: np.ndarray
    hits: np.ndarray


def classical_feet(scan: np.ndarray) -> np.ndarray:
    """Foot points (P, 2) of the classical pole detector in the sensor frame."""
    return detect_poles(scan).xy


def read_landmarks(path: Path | str, frame: Frame) -> np.ndarray:
    """Poles (P, 2) local xy from an OSM file (``power=catenary_mast``) or a CSV with a header
    ``x,y`` (local metres) or ``lon,lat`` (WGS84 degrees)."""
    path = Path(path)
    if path.suffix.lower() != ".csv":
        osm = read_osm(path, ())
        return frame.to_local(osm.mast_lonlat[:, 0], osm.mast_lonlat[:, 1])
    try:
        lines = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip()]
    except FileNotFoundError:
        raise InputError(path, "landmark file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, f"cannot read the landmark file ({type(exc).__name__})") from None
    head = [c.strip().lower() for c in lines[0].split(",")] if lines else []
    cols = next((c for c in (("x", "y"), ("lon", "lat")) if set(c) <= set(head)), None)
    if cols is None:
        raise InputError(path, "landmark CSV needs a header with x,y or lon,lat")
    idx = [head.index(c) for c in cols]
    try:
        a = np.array([[float(r.split(",")[i]) for i in idx] for r in lines[1:]]).reshape(-1, 2)
    except (ValueError, IndexError):
        raise InputError(path, "landmark CSV holds a row that is not numbers") from None
    if not np.isfinite(a).all():
        raise InputError(path, "landmark CSV holds NaN or infinite values")
    return a if cols == ("x", "y") else frame.to_local(a[:, 0], a[:, 1])


def cluster_detections(xy: np.ndarray, scan: np.ndarray, radius: float,
                       min_hits: int) -> Landmarks:  # fmt: skip
    """Single-linkage clusters of detections (D, 2) closer than ``radius``; a cluster seen in
    ``min_hits`` distinct scans becomes a pole at the median of its detections."""
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    if not len(xy):
        return Landmarks(np.zeros((0, 2)), np.zeros(0, np.int64))
    pairs = cKDTree(xy).query_pairs(radius, output_type="ndarray")
    n = len(xy)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    k, lab = connected_components(graph, directed=False)
    order = np.argsort(lab, kind="stable")
    cut = np.flatnonzero(np.diff(lab[order])) + 1
    centres, hits = [], []
    for members in np.split(order, cut):
        seen = len(np.unique(scan[members]))
        if seen >= min_hits:
            centres.append(np.median(xy[members], axis=0))
            hits.append(seen)
    return Landmarks(np.asarray(centres).reshape(-1, 2), np.asarray(hits, np.int64))


def _scan_poses(trip: Path, source: str, n: int, frame: Frame,
                loc: LocalizationConfig) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Sensor position (n, 2) and yaw (n,) per scan from the truth or the GNSS ground truth."""
    if source == "truth":
        p = read_poses(trip / "poses.txt")
        if len(p) != n:
            raise InputError(trip / "poses.txt", f"{len(p)} poses for {n} scans")
        return p[:, :2, 3], np.arctan2(p[:, 1, 0], p[:, 0, 0])
    if source != "gnss":
        raise InputError(trip, f"pose source must be 'truth' or 'gnss' (got {source!r})")
    rail = RailMap.for_trip(trip, None, loc.railmap)
    gt = ground_truth_for_trip(trip, rail, frame, loc.groundtruth)
    return gt.xy, gt.heading


def build_landmarks(trip_dir: Path | str, out_path: Path | str | None = None,
                    source: str = "truth", detector: Detector | None = None,
                    cfg: LocalizationConfig | None = None) -> Landmarks:  # fmt: skip
    """Map the poles of a trip: detect in every scan, place with ``source`` poses (``truth``
    from poses.txt or ``gnss``), cluster; write ``out_path`` (``.osm`` or ``.csv``) if given."""
    trip, loc = Path(trip_dir), cfg or LocalizationConfig()
    lm: LandmarkMapConfig = loc.landmark_map
    detector = detector or classical_feet
    scans = sorted((trip / "velodyne").glob("*.bin"))
    if not scans:
        raise InputError(trip / "velodyne", "no scans (*.bin) in the trip")
    times = read_times(trip / "times.txt")
    if len(times) != len(scans):
        raise InputError(trip / "times.txt", f"{len(times)} times for {len(scans)} scans")
    frame = read_frame(trip / "frame.json")
    pos, yaw = _scan_poses(trip, source, len(scans), frame, loc)
    step = np.diff(pos, axis=0) / np.diff(times)[:, None]  # velocity (m/s) over each period
    vel = np.vstack([step[:1], step]) if len(step) else np.zeros((1, 2))
    period = float(np.median(np.diff(times))) if len(times) > 1 else 0.0
    sweep = resolve_sweep(lm.sweep_start_deg, lm.sweep_deg, trip)  # the trip's sensor
    found, which = [], []
    for k, path in enumerate(scans):
        if path.stat().st_size % 16:
            raise InputError(path, "scan size is not a multiple of 16 bytes")
        feet = np.asarray(detector(read_scan(path)), np.float64).reshape(-1, 2)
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


def write_landmarks(path: Path | str, xy: np.ndarray, frame: Frame) -> None:
    """Write poles as OSM XML nodes (``power=catenary_mast``; ``.osm``) or CSV ``x,y``
    (local metres; any other suffix), through a temporary file and a rename."""
    path = Path(path)
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    if path.suffix.lower() == ".osm":
        lon, lat = frame.to_wgs84(xy)
        rows = ["<?xml version='1.0' encoding='UTF-8'?>",
                '<osm version="0.6" generator="railseg.localization" upload="false">']  # fmt: skip
        tag = f'\n    <tag k="power" v={quoteattr("catenary_mast")}/>\n  </node>'
        for i, (lo, la) in enumerate(zip(lon, lat, strict=True), start=1):
            rows.append(f'  <node id="-{i}" version="1" lat="{la:.9f}" lon="{lo:.9f}">{tag}')
        text = "\n".join([*rows, "</osm>", ""])
    else:
        text = "x,y\n" + "".join(f"{x:.4f},{y:.4f}\n" for x, y in xy)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise InputError(path, f"cannot write the landmark map ({exc.strerror})") from None


def truth_masts(trip_dir: Path | str) -> np.ndarray:
    """Truth masts (M, 2) local xy of a synthetic trip (``trip.json``, key ``masts``)."""
    path = Path(trip_dir) / "trip.json"
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(path, f"cannot read the trip's truth ({type(exc).__name__})") from None
    return np.array([m["xy"][:2] for m in meta.get("masts", [])], np.float64).reshape(-1, 2)


def compare_landmarks(map_xy: np.ndarray, truth_xy: np.ndarray, radius: float) -> dict:
    """Match map poles to truth one to one (closest pairs first, within ``radius``) and report
    the position errors of the matches, the missing truth poles and the spurious map poles."""
    a = np.asarray(map_xy, np.float64).reshape(-1, 2)
    b = np.asarray(truth_xy, np.float64).reshape(-1, 2)
    pairs: list[tuple[float, int, int]] = []
    if len(a) and len(b):
        d, j = cKDTree(b).query(a, k=min(4, len(b)), distance_upper_bound=radius)
        d, j = np.asarray(d).reshape(len(a), -1), np.asarray(j).reshape(len(a), -1)
        pairs = sorted((float(d[i, q]), i, int(j[i, q])) for i, q in zip(*np.nonzero(d <= radius),
                       strict=True))  # fmt: skip
    used_a, used_b, err = set(), set(), []
    for dist, i, k in pairs:
        if i not in used_a and k not in used_b:
            used_a.add(i)
            used_b.add(k)
            err.append(dist)
    e = np.asarray(err)
    stats = {"mean_m": float(e.mean()), "median_m": float(np.median(e)),
             "rmse_m": float(np.sqrt(np.mean(e**2))), "max_m": float(e.max())} if len(e) else {
             "mean_m": float("nan"), "median_m": float("nan"), "rmse_m": float("nan"),
             "max_m": float("nan")}  # fmt: skip
    return {"map": len(a), "truth": len(b), "matched": len(e), "missing": len(b) - len(e),
            "spurious": len(a) - len(e), "radius_m": float(radius), **stats}  # fmt: skip


def compare_to_trip(map_xy: np.ndarray, trip_dir: Path | str,
                    cfg: LandmarkMapConfig | None = None) -> dict:  # fmt: skip
    """:func:`compare_landmarks` against a synthetic trip's truth masts within ``compare_m``."""
    cfg = cfg or LandmarkMapConfig()
    return compare_landmarks(map_xy, truth_masts(trip_dir), cfg.compare_m)
