"""Replay a trip folder through odometry, landmarks and the rail filter; write and score it.

``replay(trip_dir, out_dir, ...)`` reads any trip in the layout of docs/architecture.md
(:mod:`railseg.localization.trip_io`), runs per scan: deskew (the last motion), KISS-ICP
(:mod:`~railseg.localization.odometry`), pole detection (:mod:`~railseg.localization.landmarks`;
the shipped scan network by default, or the classical detector), the neighbour tracks and the
own track's bend in view (:mod:`~railseg.localization.tracks_seen`,
:mod:`~railseg.localization.bend`) and the filter (:mod:`~railseg.localization.mcl`), and
writes ``estimate.tum`` (local frame, one line per scan at the scan's time), ``groundtruth.tum``
(poses.txt, else GNSS matched to the map), ``metrics.json``
(:mod:`~railseg.localization.scoring`) and ``replay.png``. A zero-point scan is counted and
moved through by the last motion, with no detections. ``confidence.csv`` holds per scan the
particle spread, the weight share of the estimate's track, its edge, and the
odometry's forward information and degeneracy. Pole detection runs in a thread beside ICP
(``landmarks.beside_odometry``, default on): onnxruntime and numpy release the GIL, so on two
cores the two stages overlap; the trajectory is the same bit for bit either way, and the stage
times in ``metrics.json`` are each stage's own wall time (beside each other, they overlap).
"""

from __future__ import annotations

import json
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railseg.errors import InputError, OutputError
from railseg.localization.bend import detect_bend
from railseg.localization.config import LocalizationConfig
from railseg.localization.filterloop import FilterLoop, Sensed
from railseg.localization.frame import Frame
from railseg.localization.groundtruth import ground_truth_from_gnss
from railseg.localization.landmarks import SEARCH_MARGIN_M, in_range, make_detector, no_detections
from railseg.localization.mcl import RailMcl
from railseg.localization.odometry import Odometry, deskew, se2
from railseg.localization.railmap import RailMap
from railseg.localization.scoring import score
from railseg.localization.sweep import resolve_sweep
from railseg.localization.tracks_seen import detect_tracks
from railseg.localization.trajectory import poses_to_xyz_yaw, write_tum
from railseg.localization.trip_io import Trip, read_trip


@dataclass
class ReplayResult:
    """What a replay produced: per-scan arrays, metrics and the files written."""

    times: np.ndarray
    xyz: np.ndarray  # (S, 3) estimate
    heading: np.ndarray
    spread: np.ndarray
    mass: np.ndarray
    degenerate: np.ndarray
    metrics: dict
    files: dict[str, Path] = field(default_factory=dict)
    inputs: list[Sensed] = field(default_factory=list)  # per scan, with ``keep_inputs``


def _fixes(trip: Trip, max_std: float) -> tuple[np.ndarray, ...]:
    g = trip.gnss
    good = g.std <= max_std
    return g.t[good], g.xy[good], g.std[good]


def truth_of(
    trip: Trip, rmap: RailMap, frame: Frame, cfg: LocalizationConfig
) -> tuple[np.ndarray, np.ndarray, str]:
    """(xyz (S, 3), yaw (S,), source): poses.txt, else GNSS matched to the map (seed IV-A)."""
    if trip.poses is not None:
        xyz, yaw = poses_to_xyz_yaw(trip.poses)
        return xyz, yaw, "poses.txt"
    gt = ground_truth_from_gnss(rmap, trip.gnss, trip.times, cfg.groundtruth)
    return np.column_stack([gt.xy, gt.z]), gt.heading, "gnss matched to the map"


def _write_confidence(path: Path, t: np.ndarray, spread: np.ndarray, mass: np.ndarray,
                      edge: np.ndarray, degen: np.ndarray, info: np.ndarray) -> None:  # fmt: skip
    rows = ["t,spread_m,mass,edge,degenerate,forward_info"] + [
        f"{a:.6f},{b:.3f},{c:.3f},{e},{int(g)},{i:.4f}"
        for a, b, c, e, g, i in zip(t, spread, mass, edge, degen, info, strict=True)
    ]
    path.write_text("\n".join(rows) + "\n")


def _odometry_and_poles(odo: Odometry, detector, pts: np.ndarray, prior: np.ndarray,
                        pool: ThreadPoolExecutor | None, timing: dict):  # fmt: skip
    """ICP and pole detection of one scan: with ``pool``, the detection runs in its thread
    while ICP runs here (onnxruntime and numpy release the GIL; the results are the same).
    Adds each stage's own wall time to ``timing`` (beside each other, they overlap)."""

    def detect():
        t = time.perf_counter()
        return detector.detect(pts), time.perf_counter() - t

    job = pool.submit(detect) if pool is not None else None
    t = time.perf_counter()
    step = odo.step(pts[:, :3], prior)
    timing["odometry"] += time.perf_counter() - t
    det, spent = job.result() if job is not None else detect()
    timing["landmarks"] += spent
    return step, det


def _progress(n: int, enabled: bool):  # rich progress over the scans, or a plain range
    if not enabled:
        return range(n)
    from rich.progress import track

    return track(range(n), description="replaying scans", transient=True)


def replay(trip_dir: Path | str, out_dir: Path | str, map_path: Path | str | None = None,
           landmarks: str = "net", model: Path | str | None = None,
           cfg: LocalizationConfig | None = None, seed: int = 0,
           progress: bool = True, keep_inputs: bool = False) -> ReplayResult:  # fmt: skip
    """Localize every scan of a trip (module docstring); writes into ``out_dir``. With
    ``keep_inputs``, the result keeps what each scan's sensing gave the filter."""
    cfg = cfg or LocalizationConfig()
    trip = read_trip(trip_dir, map_path)
    frame = trip.frame
    rmap = RailMap.from_osm(trip.map_path, frame, cfg.railmap)
    ft, fxy, fstd = _fixes(trip, cfg.measure.gnss_max_std_m)
    if len(ft) == 0:
        raise InputError(trip.root / "gnss.csv", "no good GNSS fix to start from")
    rmap.check_near(fxy[0])
    detector = make_detector(landmarks, model, cfg.landmarks)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{out}: cannot make the output folder ({exc.strerror})") from None
    ocfg = cfg.odometry  # the sweep of the trip's sensor where the settings leave it open
    start, sweep = resolve_sweep(ocfg.sweep_start_deg, ocfg.sweep_deg, trip.root)
    ocfg = ocfg.model_copy(update={"sweep_start_deg": start, "sweep_deg": sweep})
    odo = Odometry(ocfg)
    mcl = RailMcl(rmap, cfg.filter, cfg.measure, seed, cfg.tracks_seen, cfg.bend)
    loop = FilterLoop(mcl, cfg, trip.times, (ft, fxy, fstd))
    s = len(trip)
    info = np.zeros(s)
    timing = {"landmarks": 0.0, "odometry": 0.0, "filter": 0.0, "read": 0.0}
    n_empty, n_det = 0, 0
    kept: list[Sensed] = []
    lo = min(ocfg.min_range_m, cfg.landmarks.min_range_m)
    hi = max(ocfg.max_range_m, cfg.landmarks.max_range_m + SEARCH_MARGIN_M)
    pool = ThreadPoolExecutor(1, "railseg-poles") if cfg.landmarks.beside_odometry else None
    wall0, cpu0 = time.perf_counter(), time.process_time()
    try:
        for k in _progress(s, progress):
            t0 = time.perf_counter()
            scan = trip.scan(k)
            t1 = time.perf_counter()
            motion = loop.motion
            if len(scan) == 0:
                n_empty += 1
                step, det, pts = None, no_detections(), scan[:0, :3]
            else:  # what no stage uses goes first (deskew moves points by at most the motion)
                pts = scan[in_range(scan, lo, hi + abs(motion[0]))].astype(np.float64)
                pts = deskew(pts, motion, ocfg)
                step, det = _odometry_and_poles(odo, detector, pts, se2(*motion), pool, timing)
            t3 = time.perf_counter()
            seen = detect_tracks(pts, cfg.tracks_seen).offsets if cfg.tracks_seen.weight else None
            bend = detect_bend(pts, cfg.bend) if cfg.bend.weight else None
            sensed = Sensed(step, det, seen, bend)
            loop.step(k, sensed)
            timing["filter"] += time.perf_counter() - t3
            timing["read"] += t1 - t0
            info[k] = np.nan if step is None else step.forward_info
            n_det += len(det)
            if keep_inputs:
                kept.append(sensed)
    finally:
        if pool is not None:
            pool.shutdown()
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    alt = np.interp(trip.times, trip.gnss.t, trip.gnss.z)
    xyz, head = np.column_stack([loop.xy, alt]), loop.head
    files = {"estimate": out / "estimate.tum"}
    write_tum(files["estimate"], trip.times, xyz, head)
    truth = truth_of(trip, rmap, frame, cfg)
    counts = {"scans": s, "empty_scans": n_empty, "detections": n_det,
              "recoveries": loop.recoveries, "degenerate_scans": int(loop.degen.sum())}  # fmt: skip
    metrics = score(trip, rmap, xyz, loop.edges, truth, timing, (wall, cpu), loop.period, counts,
                    cfg.evaluation)  # fmt: skip
    metrics["sweep_deg"] = [start, sweep]  # first column and azimuth swept, as deskewed
    if truth is not None:
        files["groundtruth"] = out / "groundtruth.tum"
        write_tum(files["groundtruth"], trip.times, truth[0], truth[1])
    files["confidence"] = out / "confidence.csv"
    _write_confidence(files["confidence"], trip.times, loop.spread, loop.mass, loop.edges,
                      loop.degen, info)  # fmt: skip
    files["metrics"] = out / "metrics.json"
    files["metrics"].write_text(json.dumps(metrics, indent=1, sort_keys=True) + "\n")
    res = ReplayResult(trip.times, xyz, head, loop.spread, loop.mass, loop.degen, metrics, files,
                       kept)  # fmt: skip
    from railseg.localization.plot import plot_replay

    files["plot"] = plot_replay(out / "replay.png", rmap, res, truth)
    return res
