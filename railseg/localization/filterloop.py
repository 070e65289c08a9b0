"""The filter's side of a replay, scan by scan (:class:`FilterLoop`).

What a scan's sensing gave (the odometry's step, the pole detections, the neighbour tracks and
the own track's bend) goes in; the loop picks the motion the filter moves by (the odometry's,
or the assumed speed where ICP cannot see along the track), feeds it the GNSS fixes that are
due, steps :class:`~railseg.localization.mcl.RailMcl` and keeps the motion to assume for the
next scan's deskew and ICP guess. :func:`railseg.localization.replay.replay` runs it beside its
sensing; ``bench/experiments/localization_dev.py`` runs it again on the recorded sensing of a
replay, with other settings or filter seeds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railseg.localization.bend import Bend
from railseg.localization.config import LocalizationConfig
from railseg.localization.landmarks import Detections
from railseg.localization.mcl import Estimate, RailMcl
from railseg.localization.odometry import OdomStep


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


class FilterLoop:
    """Per scan: motion, due fixes and one filter step; the estimates kept in arrays."""

    def __init__(
        self,
        mcl: RailMcl,
        cfg: LocalizationConfig,
        times: np.ndarray,
        fixes: tuple[np.ndarray, np.ndarray, np.ndarray],
    ) -> None:
        self.mcl, self.cfg, self.times = mcl, cfg, times
        self.ft, self.fxy, self.fstd = fixes
        s = len(times)
        self.period = float(np.median(np.diff(times))) if s > 1 else 0.1
        #: the motion (dx, dy, dyaw) assumed for the next scan (deskew, ICP guess)
        self.motion = (start_speed(self.ft, self.fxy) * self.period, 0.0, 0.0)
        self.v_est = self.motion[0]
        self.xy, self.head = np.zeros((s, 2)), np.zeros(s)
        self.spread, self.mass = np.zeros(s), np.zeros(s)
        self.degen, self.edges = np.zeros(s, bool), np.zeros(s, np.int64)
        self.recoveries = 0
        self.fi, self.t_fix = 1, self.ft[0]
        mcl.start(self.fxy[0], float(self.fstd[0]))

    def _due_fix(self, k: int) -> tuple[np.ndarray, float, float] | None:
        """The fix ``(xy, std, t)`` to use at scan k: every fix while the particles spread, else
        one per ``gnss_interval_s`` (their errors correlate), moved ahead to the scan's time."""
        m, fix = self.cfg.measure, None
        while self.fi < len(self.ft) and self.ft[self.fi] <= self.times[k]:
            dense = self.mcl.spread > m.gnss_dense_spread_m
            if dense or self.ft[self.fi] - self.t_fix >= m.gnss_interval_s - 1e-6:
                lag = self.times[k] - self.ft[self.fi]
                h = self.head[k - 1] if k else 0.0
                ahead = self.motion[0] / self.period * lag if k else 0.0
                fix = (
                    self.fxy[self.fi] + ahead * np.array([np.cos(h), np.sin(h)]),
                    float(self.fstd[self.fi]),
                    float(self.ft[self.fi]),
                )
                self.t_fix = self.ft[self.fi]
            self.fi += 1
        return fix

    def step(self, k: int, sensed: Sensed) -> Estimate:
        """Scan k (in order, from 0)."""
        st = sensed.step
        if st is None or k == 0:
            dx, dy, dyaw, bad = (*self.motion, True)
        elif st.degenerate:  # ICP cannot see along the track: keep the assumed speed
            dx, dy, dyaw, bad = self.motion[0], st.dy, st.dyaw, True
        else:
            dx, dy, dyaw, bad = st.dx, st.dy, st.dyaw, False
        fix = self._due_fix(k)
        det = sensed.det
        est = self.mcl.step(
            dx, dy, dyaw, bad, det.foot_xy, det.sigma, fix, sensed.seen, sensed.bend
        )
        self.xy[k], self.head[k] = est.xy, est.heading
        self.spread[k], self.mass[k], self.degen[k] = est.spread_m, est.mass, bad
        self.edges[k] = est.edge
        self.recoveries += est.recovered
        self._next_motion(st, k)
        return est

    def _next_motion(self, st: OdomStep | None, k: int) -> None:
        """The odometry's motion where it is constrained; else the filter's forward motion,
        smoothed over ``motion_smoothing`` scans."""
        if k == 0:
            return
        d = self.xy[k] - self.xy[k - 1]
        h = self.head[k - 1]
        fwd = float(np.cos(h) * d[0] + np.sin(h) * d[1])
        fc = self.cfg.filter
        if abs(fwd - self.v_est) < fc.max_jump_m:  # a jump of the mode is not a motion
            self.v_est += (fwd - self.v_est) / fc.motion_smoothing
        if st is not None and not st.degenerate:
            self.motion = (st.dx, st.dy, st.dyaw)
            return
        dy, dyaw = (0.0, 0.0) if st is None else (st.dy, st.dyaw)
        self.motion = (self.v_est, dy, dyaw)
