"""One scan as it comes in: its points and GNSS fixes checked (:func:`check_scan`,
:func:`check_fix_rows`: one-line :class:`~railseg.errors.InputError`) and its sensing
(:class:`Sensing`), which :class:`~railseg.localization.localizer.Localizer` hands to the
filter (:class:`~railseg.localization.filterloop.FilterLoop`) scan by scan.

Per scan: deskew (the last motion), KISS-ICP (:mod:`~railseg.localization.odometry`) and pole
detection (:mod:`~railseg.localization.landmarks`) side by side, the neighbour tracks and the
own track's bend in view (:mod:`~railseg.localization.tracks_seen`,
:mod:`~railseg.localization.bend`) at the gauge of the edge the filter is on (the map's
``gauge`` tag, else ``classical.rails.gauge``), and the filter step
(:class:`~railseg.localization.filterloop.FilterLoop`). Pole detection runs in a thread beside
ICP (``landmarks.beside_odometry``): onnxruntime and numpy release the GIL, so on two cores the
two stages overlap; the result is the same bit for bit either way, and the stage times are each
stage's own wall time (beside each other, they overlap). A zero-point scan gives no odometry
step and no detections (the filter moves it by the last motion).
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from railseg.classical.config import RailsConfig
from railseg.errors import InputError
from railseg.localization.bend import detect_bend
from railseg.localization.config import LocalizationConfig
from railseg.localization.filterloop import Sensed
from railseg.localization.landmarks import (
    SEARCH_MARGIN_M,
    PoleDetector,
    in_range,
    no_detections,
)
from railseg.localization.odometry import Odometry, OdometryConfig, OdomStep, deskew, se2
from railseg.localization.tracks_seen import tracks_in_view


def check_scan(scan: object, t: float) -> np.ndarray:
    """``scan`` as float32 (N, 4): (N, 4) x, y, z, intensity or (N, 3) (intensity 0), finite
    coordinates; an InputError otherwise."""
    where = f"scan at t={t:g}"
    try:
        a = np.asarray(scan)
    except (TypeError, ValueError):
        raise InputError(where, "the scan is not an array of points") from None
    if a.ndim != 2 or a.shape[1] not in (3, 4):
        raise InputError(where, f"shape {a.shape}: a scan is (N, 4) x, y, z, intensity or (N, 3)")
    if a.dtype.kind not in "fiu":
        raise InputError(where, f"the scan holds {a.dtype} values, not numbers")
    a = a.astype(np.float32, copy=False)
    if not np.isfinite(a).all() and not np.isfinite(a[:, :3]).all():  # the fast test first
        raise InputError(where, "scan has NaN or infinite coordinates")
    if a.shape[1] == 3:
        a = np.hstack([a, np.zeros((len(a), 1), np.float32)])
    return a


def check_fix_rows(gnss: object) -> np.ndarray:
    """GNSS fixes as (F, 5) float64 ``t, x, y, std_m, z`` (z NaN where not given) from one
    ``(t, x, y, std_m[, z])`` or rows of them; an InputError otherwise."""
    need = "a fix is (t, x, y, std_m) or (t, x, y, std_m, z), local frame; several are rows"
    try:
        a = np.asarray(gnss, np.float64)
    except (TypeError, ValueError):
        raise InputError("gnss", f"the fixes are not numbers: {need}") from None
    if a.ndim == 1:
        a = a[None]
    if a.ndim != 2 or a.shape[1] not in (4, 5):
        raise InputError("gnss", f"shape {np.shape(gnss)}: {need}")
    if a.shape[1] == 4:
        a = np.hstack([a, np.full((len(a), 1), np.nan)])
    if not np.isfinite(a[:, :4]).all():
        raise InputError("gnss", "a fix holds NaN or infinite t, x, y or std_m (no fix: None)")
    if (a[:, 3] < 0).any():
        raise InputError("gnss", "std_m out of range (negative)")
    return a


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
