"""The per-scan stage of a replay: each scan's sensing, then one filter step.

Per scan: deskew (the last motion), KISS-ICP (:mod:`~railseg.localization.odometry`) and pole
detection (:mod:`~railseg.localization.landmarks`) side by side, the neighbour tracks and the
own track's bend in view (:mod:`~railseg.localization.tracks_seen`,
:mod:`~railseg.localization.bend`) at the gauge of the edge the filter is on (the map's
``gauge`` tag, else ``classical.rails.gauge``), and the filter step
(:class:`~railseg.localization.filterloop.FilterLoop`). Pole detection runs in a thread beside
ICP (``landmarks.beside_odometry``): onnxruntime and numpy release the GIL, so on two cores the
two stages overlap; the result is the same bit for bit either way, and the stage times are each
stage's own wall time (beside each other, they overlap). A zero-point scan is counted and moved
through by the last motion, with no detections.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from railseg.classical.config import RailsConfig
from railseg.localization.bend import detect_bend
from railseg.localization.config import LocalizationConfig
from railseg.localization.filterloop import FilterLoop, Sensed
from railseg.localization.landmarks import (
    SEARCH_MARGIN_M,
    PoleDetector,
    in_range,
    no_detections,
)
from railseg.localization.odometry import Odometry, OdometryConfig, OdomStep, deskew, se2
from railseg.localization.railmap import RailMap
from railseg.localization.tracks_seen import tracks_in_view
from railseg.localization.trip_io import Trip


@dataclass
class ScanRun:
    """What the per-scan stage gave: the filter's arrays (in ``loop``) and the counts."""

    loop: FilterLoop
    info: np.ndarray  # (S,) the odometry's forward information, NaN for an empty scan
    timing: dict[str, float]
    clock: tuple[float, float]  # wall and CPU seconds of the loop
    empty: int = 0
    detections: int = 0
    kept: list[Sensed] = field(default_factory=list)


class Sensing:
    """One scan's sensing (module docstring), for a trip's odometry settings ``ocfg``."""

    def __init__(
        self,
        cfg: LocalizationConfig,
        ocfg: OdometryConfig,
        detector: PoleDetector,
        rails: RailsConfig,
    ) -> None:
        self.cfg, self.ocfg, self.detector, self.rails = cfg, ocfg, detector, rails
        self.odo = Odometry(ocfg)
        self.lo = min(ocfg.min_range_m, cfg.landmarks.min_range_m)
        self.hi = max(ocfg.max_range_m, cfg.landmarks.max_range_m + SEARCH_MARGIN_M)
        self.timing = {"landmarks": 0.0, "odometry": 0.0, "filter": 0.0, "read": 0.0}
        self.pool: ThreadPoolExecutor | None = None
        if cfg.landmarks.beside_odometry:
            self.pool = ThreadPoolExecutor(1, "railseg-poles")

    def close(self) -> None:
        """Stop the detection thread (after its running scan)."""
        if self.pool is not None:
            self.pool.shutdown()

    def sense(self, scan: np.ndarray, motion: tuple[float, float, float], gauge: float) -> Sensed:
        """The sensing of one scan (N, 4), given the motion assumed for it and the track's gauge."""
        if len(scan) == 0:
            step, det, pts = None, no_detections(), scan[:0, :3]
        else:  # what no stage uses goes first (deskew moves points by at most the motion)
            pts = scan[in_range(scan, self.lo, self.hi + abs(motion[0]))].astype(np.float64)
            pts = deskew(pts, motion, self.ocfg)
            step, det = self._odometry_and_poles(pts, se2(*motion))
        t = time.perf_counter()
        ts, bc = self.cfg.tracks_seen, self.cfg.bend
        seen = tracks_in_view(pts, ts, self.rails, gauge).offsets if ts.weight else None
        bend = detect_bend(pts, bc, self.rails, gauge) if bc.weight else None
        self.timing["filter"] += time.perf_counter() - t  # with the filter's step, as the terms
        return Sensed(step, det, seen, bend)

    def _odometry_and_poles(self, pts: np.ndarray, prior: np.ndarray) -> tuple[OdomStep, object]:
        """ICP here and pole detection in the pool's thread (or here, after it); each stage's
        own wall time is added to ``timing``."""

        def detect():
            t = time.perf_counter()
            return self.detector.detect(pts), time.perf_counter() - t

        job = self.pool.submit(detect) if self.pool is not None else None
        t = time.perf_counter()
        step = self.odo.step(pts[:, :3], prior)
        self.timing["odometry"] += time.perf_counter() - t
        det, spent = job.result() if job is not None else detect()
        self.timing["landmarks"] += spent
        return step, det


def _progress(n: int, enabled: bool):
    """Rich progress over the scans, or a plain range."""
    if not enabled:
        return range(n)
    from rich.progress import track

    return track(range(n), description="replaying scans", transient=True)


def run_scans(
    trip: Trip,
    rmap: RailMap,
    loop: FilterLoop,
    sensing: Sensing,
    progress: bool,
    keep_inputs: bool,
    at: list[int],
) -> ScanRun:
    """Every scan of ``trip`` in order; ``at[0]`` is the scan being worked on (for the line of
    an interrupt). With ``keep_inputs``, what each scan's sensing gave is kept."""
    s = len(trip)
    run = ScanRun(loop, np.zeros(s), sensing.timing, (0.0, 0.0))
    timing, default = sensing.timing, sensing.rails.gauge
    edge = int(rmap.nearest(loop.fxy[0])[0][0])  # until the filter has an edge: the first fix's
    wall0, cpu0 = time.perf_counter(), time.process_time()
    try:
        for k in _progress(s, progress):
            at[0] = k
            t0 = time.perf_counter()
            scan = trip.scan(k)
            t1 = time.perf_counter()
            sensed = sensing.sense(scan, loop.motion, rmap.gauge_of(edge, default))
            t3 = time.perf_counter()
            loop.step(k, sensed)
            edge = int(loop.edges[k])
            timing["filter"] += time.perf_counter() - t3
            timing["read"] += t1 - t0
            run.info[k] = np.nan if sensed.step is None else sensed.step.forward_info
            run.empty += len(scan) == 0
            run.detections += len(sensed.det)
            if keep_inputs:
                run.kept.append(sensed)
    finally:
        sensing.close()
    run.clock = (time.perf_counter() - wall0, time.process_time() - cpu0)
    return run
