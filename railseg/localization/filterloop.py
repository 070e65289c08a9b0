"""The filter's side of localization, scan by scan (:class:`FilterLoop`).

What a scan's sensing gave (the odometry's step, the pole detections, the neighbour tracks and
the own track's bend) goes in; the loop picks the motion the filter moves by (the odometry's,
or the assumed speed where ICP cannot see along the track), feeds it the GNSS fixes that are
due, steps :class:`~railseg.localization.mcl.RailMcl` and keeps the motion to assume for the
next scan's deskew and ICP guess. It grows scan by scan and takes fixes as they arrive
(:meth:`FilterLoop.add_fixes`), so :class:`railseg.localization.localizer.Localizer` runs it
on a stream; :func:`trip_loop` sets one up for a recorded trip as ``railseg replay`` runs it
(the trip's scan period and start speed, :func:`trip_priors`, and every fix queued), which
``bench/experiments/localization_dev.py`` re-runs on the recorded sensing of a replay.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railseg.localization.bend import Bend
from railseg.localization.config import LocalizationConfig
from railseg.localization.landmarks import Detections
from railseg.localization.mcl import Estimate, RailMcl
from railseg.localization.odometry import OdomStep

#: the scan period (s) assumed until two scans have been seen, when none is given
DEFAULT_PERIOD = 0.1
#: time differences of the latest scans whose median is the period, when none is given
PERIOD_WINDOW = 100


@dataclass
class Sensed:
    """What one scan's sensing gave the filter (None: an empty scan, or the term off)."""

    step: OdomStep | None
    det: Detections
    seen: np.ndarray | None
    bend: Bend | None


def start_speed(t: np.ndarray, xy: np.ndarray, window_s: float = 3.0) -> float:
    """Median speed between consecutive fixes of the first ``window_s`` (robust to one bad fix),
    at most 100 m/s."""
    sel = np.flatnonzero(t <= t[0] + window_s)
    if len(sel) < 2:
        return 0.0
    v = np.hypot(*np.diff(xy[sel], axis=0).T) / np.diff(t[sel])
    return float(min(np.median(v), 100.0))


def trip_priors(times: np.ndarray, ft: np.ndarray, fxy: np.ndarray) -> tuple[float, float]:
    """(period, start speed) of a recorded trip: the median of its scan time differences
    (:data:`DEFAULT_PERIOD` for one scan) and :func:`start_speed` of its good fixes."""
    period = float(np.median(np.diff(times))) if len(times) > 1 else DEFAULT_PERIOD
    return period, start_speed(ft, fxy)


class FilterLoop:
    """Per scan: motion, due fixes and one filter step; the estimates kept scan by scan.

    ``period`` (s) and ``speed`` (m/s, the motion assumed before odometry has any) are known
    beforehand or left None: then the period is the median of the last :data:`PERIOD_WINDOW`
    time differences (:data:`DEFAULT_PERIOD` before the second scan) and the speed is
    :func:`start_speed` of the fixes queued when the loop starts. Fixes are queued with
    :meth:`add_fixes`; :meth:`start` spreads the particles around the first one.
    """

    def __init__(
        self,
        mcl: RailMcl,
        cfg: LocalizationConfig,
        period: float | None = None,
        speed: float | None = None,
    ) -> None:
        self.mcl, self.cfg = mcl, cfg
        self.fixed_period = period
        self.period = DEFAULT_PERIOD if period is None else float(period)
        self.speed = speed
        self.ft, self.fxy, self.fstd = np.zeros(0), np.zeros((0, 2)), np.zeros(0)
        #: the motion (dx, dy, dyaw) assumed for the next scan (deskew, ICP guess)
        self.motion = (0.0, 0.0, 0.0)
        self.v_est = 0.0
        self._t: list[float] = []
        self._xy: list[np.ndarray] = []
        self._head: list[float] = []
        self._spread: list[float] = []
        self._mass: list[float] = []
        self._degen: list[bool] = []
        self._odom: list[float] = []
        self._edges: list[int] = []
        self.recoveries = 0
        #: whether the last scan moved by the assumed motion (degenerate or no odometry)
        self.degenerate = True
        self.started = False
        self.fi, self.t_fix = 0, 0.0

    def add_fixes(self, t: np.ndarray, xy: np.ndarray, std: np.ndarray) -> None:
        """Queue good fixes (F,), (F, 2), (F,), later than those queued before."""
        self.ft = np.concatenate([self.ft, np.asarray(t, np.float64).reshape(-1)])
        self.fxy = np.concatenate([self.fxy, np.asarray(xy, np.float64).reshape(-1, 2)])
        self.fstd = np.concatenate([self.fstd, np.asarray(std, np.float64).reshape(-1)])

    def start(self) -> None:
        """Start the filter at the first queued fix (one is needed)."""
        if self.speed is None:
            self.speed = start_speed(self.ft, self.fxy)
        self.motion = (self.speed * self.period, 0.0, 0.0)
        self.v_est = self.motion[0]
        self.fi, self.t_fix, self.started = 1, self.ft[0], True
        self.mcl.start(self.fxy[0], float(self.fstd[0]))

    # -- the estimates so far, one row per scan -------------------------------------------
    times = property(lambda self: np.array(self._t, np.float64), doc="(S,) scan times")
    xy = property(lambda self: np.array(self._xy, np.float64).reshape(-1, 2), doc="(S, 2) local")
    head = property(lambda self: np.array(self._head, np.float64), doc="(S,) heading (rad)")
    spread = property(lambda self: np.array(self._spread, np.float64), doc="(S,) spread (m)")
    mass = property(lambda self: np.array(self._mass, np.float64), doc="(S,) estimate's share")
    degen = property(lambda self: np.array(self._degen, bool), doc="(S,) moved as assumed")
    odom_dx = property(
        lambda self: np.array(self._odom, np.float64),
        doc="(S,) the odometry's forward motion (m), NaN where the scan moved as assumed",
    )
    edges = property(lambda self: np.array(self._edges, np.int64), doc="(S,) estimate's edge")

    # -- one scan ---------------------------------------------------------------------------
    def _due_fix(self, t: float, k: int) -> tuple[np.ndarray, float, float] | None:
        """The fix ``(xy, std, t)`` to use at scan k (time t): every fix while the particles
        spread, else one per ``gnss_interval_s`` (their errors correlate), moved ahead to the
        scan's time."""
        m, fix = self.cfg.measure, None
        while self.fi < len(self.ft) and self.ft[self.fi] <= t:
            dense = self.mcl.spread > m.gnss_dense_spread_m
            if dense or self.ft[self.fi] - self.t_fix >= m.gnss_interval_s - 1e-6:
                lag = t - self.ft[self.fi]
                h = self._head[k - 1] if k else 0.0
                ahead = self.motion[0] / self.period * lag if k else 0.0
                fix = (
                    self.fxy[self.fi] + ahead * np.array([np.cos(h), np.sin(h)]),
                    float(self.fstd[self.fi]),
                    float(self.ft[self.fi]),
                )
                self.t_fix = self.ft[self.fi]
            self.fi += 1
        return fix

    def _update_period(self, t: float) -> None:
        if self.fixed_period is None and self._t:
            dt = np.diff(np.r_[self._t[-PERIOD_WINDOW:], t])
            self.period = float(np.median(dt))

    def step(self, t: float, sensed: Sensed) -> Estimate:
        """The scan at time ``t`` (after the previous one's; the loop started)."""
        k = len(self._t)
        self._update_period(t)
        st = sensed.step
        if st is None or k == 0:
            dx, dy, dyaw, bad = (*self.motion, True)
        elif st.degenerate:  # ICP cannot see along the track: keep the assumed speed
            dx, dy, dyaw, bad = self.motion[0], st.dy, st.dyaw, True
        else:
            dx, dy, dyaw, bad = st.dx, st.dy, st.dyaw, False
        fix = self._due_fix(t, k)
        det = sensed.det
        est = self.mcl.step(
            dx, dy, dyaw, bad, det.foot_xy, det.sigma, fix, sensed.seen, sensed.bend
        )
        self._t.append(float(t))
        self._xy.append(np.array(est.xy, np.float64).reshape(2))
        self._head.append(float(est.heading))
        self._spread.append(float(est.spread_m))
        self._mass.append(float(est.mass))
        self._degen.append(bool(bad))
        self._odom.append(float("nan") if bad else float(dx))
        self.degenerate = bool(bad)
        self._edges.append(int(est.edge))
        self.recoveries += est.recovered
        self._next_motion(st, k)
        return est

    def _next_motion(self, st: OdomStep | None, k: int) -> None:
        """The odometry's motion where it is constrained; else the filter's forward motion,
        smoothed over ``motion_smoothing`` scans."""
        if k == 0:
            return
        d = self._xy[k] - self._xy[k - 1]
        h = self._head[k - 1]
        fwd = float(np.cos(h) * d[0] + np.sin(h) * d[1])
        fc = self.cfg.filter
        if abs(fwd - self.v_est) < fc.max_jump_m:  # a jump of the mode is not a motion
            self.v_est += (fwd - self.v_est) / fc.motion_smoothing
        if st is not None and not st.degenerate:
            self.motion = (st.dx, st.dy, st.dyaw)
            return
        dy, dyaw = (0.0, 0.0) if st is None else (st.dy, st.dyaw)
        self.motion = (self.v_est, dy, dyaw)


def due_fixes(times: np.ndarray, ft: np.ndarray, good: np.ndarray) -> np.ndarray:
    """(S,) per scan time the end of the fixes ``ft`` due by it; the first scan gets the first
    ``good`` one at least, whatever its time (the filter starts there)."""
    due = np.searchsorted(ft, times, side="right")
    due[0] = max(due[0], int(np.flatnonzero(good)[0]) + 1)
    return np.maximum.accumulate(due)


def trip_loop(
    mcl: RailMcl,
    cfg: LocalizationConfig,
    times: np.ndarray,
    fixes: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> FilterLoop:
    """A started loop for a recorded trip's scan ``times`` and good ``fixes`` (t, xy, std):
    :func:`trip_priors`, every fix queued (each is used once its time has come)."""
    loop = FilterLoop(mcl, cfg, *trip_priors(times, fixes[0], fixes[1]))
    loop.add_fixes(*fixes)
    loop.start()
    return loop
