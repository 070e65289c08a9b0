"""Two ways back for a rail filter (:class:`~railseg.localization.mcl.RailMcl`) that is lost.

- **Re-injection around GNSS fixes** (:meth:`Recovery.check_fix`): after ``recover_after``
  good fixes in a row farther than ``recover_gate_m`` (or three of their std) from the estimate,
  ``inject_fraction`` of the particles are drawn anew around the fix, with full weight.
- **Reseeding along the track where poles are seen** (:meth:`Recovery.reseed_along`): on
  every scan with pole detections, about ``reseed_fraction`` of the particles are moved to
  the heaviest particle's track and direction, up to ``reseed_radius_m`` ahead of or behind
  it (uniform), with ``reseed_weight`` times the particles' mean weight, before the scan's
  measurements weigh them (none while the particles spread wider than
  ``reseed_max_spread_m``). Where the estimate is right they weigh less and are resampled
  away. Where it is off along the track by
  more than the landmark term's tau (an odometry that reported too little motion while a train
  passed, a stop where the particles' spread grew but the error did not shrink), every
  particle of the mass pays the same capped cost and the poles cannot say which is better;
  the reseeded ones near the truth match the poles and take over within a few scans. This is
  the random-particle injection of augmented MCL (Thrun, Burgard and Fox, *Probabilistic
  Robotics*, 8.3.5), kept on the rail graph and near the estimate; with ``--gnss first`` it is
  the only way back. A reseeded particle needs several nats of pole evidence before it
  outweighs a particle of the mass (0.001: about 7), so one false pole does not move the
  estimate.
"""

from __future__ import annotations

import numpy as np

from railseg.localization.filter_config import FilterConfig
from railseg.localization.hop import RailGraph


class Recovery:
    """The two ways back, as methods of the filter (:class:`~.mcl.RailMcl` inherits them):
    they read and move its particles, and it draws them around a point and forgets their
    GNSS history (``init_radius``, ``draw_around``, ``forget``)."""

    cfg: FilterConfig
    map: RailGraph
    rng: np.random.Generator
    edge: np.ndarray
    frac: np.ndarray
    dirn: np.ndarray
    lat: np.ndarray
    logw: np.ndarray
    misses: int
    spread: float
    heading: float | None

    def check_fix(self, xy: np.ndarray, fix: tuple[np.ndarray, float]) -> bool:
        """Count a good fix that disagrees with the estimate at ``xy``; re-inject around it
        after enough of them in a row. True where particles were drawn anew."""
        cfg = self.cfg
        gate = max(cfg.recover_gate_m, 3.0 * fix[1])
        if np.hypot(*(xy - fix[0])) <= gate:
            self.misses = 0
            return False
        self.misses += 1
        if self.misses < cfg.recover_after:
            return False
        self.misses = 0
        n = len(self.edge)
        k = max(1, int(round(cfg.inject_fraction * n)))
        idx = np.sort(self.rng.choice(n, k, replace=False))
        e, f, d, la = self.draw_around(np.asarray(fix[0], float), self.init_radius(fix[1]), k)
        self.edge[idx], self.frac[idx], self.dirn[idx], self.lat[idx] = e, f, d, la
        self.logw[idx] = np.max(self.logw)  # drawn anew with full weight
        self.forget(idx)
        return True

    def reseed_along(self, detections: int) -> int:
        """Move a binomial draw of ``reseed_fraction`` of the particles along the heaviest
        one's track (module docstring), on a scan with ``detections`` poles; how many moved."""
        cfg = self.cfg
        if cfg.reseed_fraction <= 0 or detections == 0 or self.heading is None:
            return 0  # off, nothing to judge them by, or not started
        if self.spread > cfg.reseed_max_spread_m:
            return 0  # the particles cover metres already
        n = len(self.edge)
        k = int(self.rng.binomial(n, cfg.reseed_fraction))
        if k == 0:
            return 0
        top = int(np.argmax(self.logw))
        idx = np.sort(self.rng.choice(n, k, replace=False))
        off = self.rng.uniform(-cfg.reseed_radius_m, cfg.reseed_radius_m, k)
        at = (np.full(k, v[top]) for v in (self.edge, self.frac, self.dirn))
        e, f, d = self.map.move(*at, off, self.rng)
        self.edge[idx], self.frac[idx], self.dirn[idx] = e, f, d
        self.lat[idx] = np.clip(
            self.lat[top] + self.rng.normal(0.0, cfg.lat_std_m, k), -cfg.lat_max_m, cfg.lat_max_m
        )
        mean = np.logaddexp.reduce(self.logw) - np.log(n)  # the mean weight, before the move
        self.logw[idx] = mean + np.log(cfg.reseed_weight)
        self.forget(idx)
        return k
