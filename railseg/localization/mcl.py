"""Monte Carlo localization on the rail graph (the method of docs/architecture.md, README).

A particle is ``(edge, frac, direction)`` on a :class:`~railseg.localization.railmap.RailMap`
plus a lateral offset ``lat`` (m, left of the direction of travel; maps are off by decimetres).
Per scan:

1. *motion*: the odometry's forward displacement plus Gaussian noise ``a0 + a1 |dx|``, larger
   while the odometry is degenerate, moved along the graph through switches (RailMap.move);
2. *measurement*: (a) motion term, robust (Cauchy) in the distance between the graph-constrained
   and the unconstrained new position and in the heading change; (b) landmark term: each
   detection goes into the particle's frame, is matched to the nearest map pole (non-exclusive;
   missed map poles ignored), ``d = min(||f_map - f_det||, tau)`` and Gaussian weighting;
   (c) GNSS, optional and gated, while its fixes are good (:mod:`railseg.localization.measure`;
   with ``gnss_tau_s``, each particle carries its estimate of the receiver's bias); (d) the
   neighbour tracks the LiDAR sees beside the train (:mod:`railseg.localization.tracks_seen`)
   and the way the own track bends ahead (:mod:`railseg.localization.bend`). (b) and (d) are
   the scene a scan sees: with ``scene_full_m`` set (off by default) they weigh by the motion
   since the last scan, in full from it (:mod:`railseg.localization.scene`: a standing train
   sees one scene), and a fix weighs as the scene of its scan does, down to
   ``gnss_still_share``;
3. low-variance resampling when N_eff drops below ``resample_ratio * N``.

Initialisation spreads particles along the edges near the first good GNSS fix, both
directions. Recovery (:mod:`railseg.localization.recovery`): after ``recover_after`` good
fixes in a row disagree with the estimate, ``inject_fraction`` of the particles are drawn anew
around the fix; on every scan with poles, ``reseed_fraction`` of them are moved along the
estimate's track within ``reseed_radius_m``, at low weight. After every scan
``hop_fraction`` of them are offered the same place on a parallel track
(:mod:`railseg.localization.hop`, weight cut by ``hop_weight``), so that a filter locked on the
adjacent track comes back; ``hop_flip`` of those reverse while the motion is under
``flip_below_m`` (standing, the other track backwards is the twin of the right one forwards).
One seeded Generator: same seed, same trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railseg.localization.bend import Bend, BendConfig
from railseg.localization.filter_config import FilterConfig
from railseg.localization.hop import RailGraph, parallel_hops
from railseg.localization.measure import (
    GnssMemory,
    GnssScatter,
    MeasureConfig,
    dead_end_loglik,
    gnss_loglik,
    motion_loglik,
)
from railseg.localization.recovery import Recovery
from railseg.localization.scene import SceneView, scene_weight
from railseg.localization.tracks_seen import SeenHold, TracksSeenConfig


@dataclass
class Estimate:
    """The filter's answer for one scan."""

    xy: np.ndarray  # (2,) local frame
    heading: float
    edge: int
    spread_m: float  # weighted std of all particles (m)
    mass: float  # weight share of the particles pooled into the estimate
    recovered: bool


class RailMcl(Recovery):
    """The particle filter; :meth:`start`, then :meth:`step` once per scan."""

    def __init__(
        self,
        railmap: RailGraph,
        cfg: FilterConfig | None = None,
        mcfg: MeasureConfig | None = None,
        seed: int = 0,
        tcfg: TracksSeenConfig | None = None,
        bcfg: BendConfig | None = None,
    ) -> None:
        self.map, self.bcfg = railmap, bcfg or BendConfig()
        self.cfg = cfg or FilterConfig()
        self.mcfg, self.tcfg = mcfg or MeasureConfig(), tcfg or TracksSeenConfig()
        self.rng = np.random.default_rng(seed)
        n = self.cfg.particles
        self.edge = np.zeros(n, np.int64)
        self.frac = np.zeros(n)
        self.dirn = np.ones(n, np.int64)
        self.lat = np.zeros(n)
        self.logw = np.zeros(n)
        self.misses = 0
        self.spread = 0.0  # particle spread of the last estimate (m)
        self.xy, self.heading = np.zeros(2), None  # the last estimate (float | None)
        self.scatter = GnssScatter(self.mcfg)  # how far recent fixes disagree among themselves
        self.held = SeenHold(self.tcfg)  # the last neighbour track seen on each side
        self.memory = GnssMemory(self.mcfg, n)  # each particle's GNSS bias (gnss_tau_s)
        self._cache: tuple[np.ndarray, np.ndarray] | None = None
        self.view: SceneView | None = None  # the last scan's (:mod:`.scene`)

    # -- state --------------------------------------------------------------------------
    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Sensor xy (N, 2) and smoothed heading (N,) of every particle (cached)."""
        if self._cache is None:
            self._cache = self._poses(self.edge, self.frac, self.dirn, self.lat)
        return self._cache

    def _poses(
        self, edge: np.ndarray, frac: np.ndarray, dirn: np.ndarray, lat: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        m, w = self.map, self.cfg.heading_window_m
        xy, h0 = m.pose(edge, frac, dirn)
        ahead = m.move(edge, frac, dirn, w, np.random.default_rng(0))
        behind = m.move(edge, frac, dirn, -w, np.random.default_rng(0))
        a, b = m.pose(ahead[0], ahead[1])[0], m.pose(behind[0], behind[1])[0]
        v = a - b
        ok = np.hypot(v[:, 0], v[:, 1]) > 0.5 * w
        h = np.where(ok, np.arctan2(v[:, 1], v[:, 0]), h0)
        left = np.column_stack([-np.sin(h), np.cos(h)])
        return xy + lat[:, None] * left, h

    def draw_around(self, xy: np.ndarray, radius: float, n: int) -> tuple[np.ndarray, ...]:
        r = radius * np.sqrt(self.rng.random(n))
        a = self.rng.uniform(-np.pi, np.pi, n)
        pts = xy + np.column_stack([r * np.cos(a), r * np.sin(a)])
        edge, frac, _, _ = self.map.nearest(pts)
        dirn = np.where(self.rng.random(n) < 0.5, 1, -1).astype(np.int64)
        lat = self.rng.normal(0.0, 0.1, n)
        return edge, frac, dirn, lat

    def forget(self, idx: np.ndarray) -> None:
        """These particles were drawn anew or moved: no GNSS history, poses recomputed."""
        self.memory.forget(idx)
        self._cache = None

    def init_radius(self, fix_std: float) -> float:
        """How far around a fix of ``fix_std`` particles are drawn (m): at the start and on
        re-injection."""
        return max(self.cfg.init_radius_m, self.cfg.init_sigmas * fix_std)

    def start(self, fix_xy: np.ndarray, fix_std: float) -> None:
        """Spread particles along the edges near the first fix, both directions."""
        radius = self.init_radius(fix_std)
        self.edge, self.frac, self.dirn, self.lat = self.draw_around(
            np.asarray(fix_xy, float), radius, self.cfg.particles
        )
        self.logw = np.zeros(self.cfg.particles)
        self._cache = None
        if self.cfg.start_weighed:  # the start is a fix too, but it may be worse than it says
            ll = gnss_loglik(self.poses()[0], np.asarray(fix_xy, float), fix_std, self.mcfg)
            self.logw = np.maximum(ll - ll.max(), np.log(self.cfg.start_floor))
        self.spread = radius
        self.memory = GnssMemory(self.mcfg, self.cfg.particles)

    # -- one scan ----------------------------------------------------------------------
    def noise(self, dx: float, degenerate: bool) -> float:
        """The std of the along-track motion noise of a step of ``dx`` m (m)."""
        c = self.cfg
        a0, a1 = (c.degenerate_a0_m, c.degenerate_a1) if degenerate else (c.a0_m, c.a1)
        return a0 + a1 * abs(dx)

    def predict(self, dx: float, dyaw: float, degenerate: bool) -> tuple[np.ndarray, ...]:
        """Move every particle by the odometry; returns what the motion term needs."""
        c = self.cfg
        n = len(self.edge)
        old_xy, old_h = self.poses()
        dist = dx + self.rng.normal(0.0, 1.0, n) * self.noise(dx, degenerate)
        self.edge, self.frac, self.dirn = self.map.move(
            self.edge, self.frac, self.dirn, dist, self.rng
        )
        self.lat = np.clip(
            self.lat + self.rng.normal(0.0, c.lat_std_m, n), -c.lat_max_m, c.lat_max_m
        )
        self._cache = None
        return old_xy, old_h

    def step(
        self,
        dx: float,
        dy: float,
        dyaw: float,
        degenerate: bool,
        feet: np.ndarray,
        sigma: np.ndarray,
        fix: tuple | None = None,
        seen: np.ndarray | None = None,
        bend: Bend | None = None,
    ) -> Estimate:
        """One scan: odometry ``(dx, dy, dyaw)``, detections (P, 2) with ``sigma`` (P,), an
        optional good GNSS fix ``(xy, std[, t])`` moved to the scan time, and the offsets
        (K,) of the neighbour tracks seen (m, left positive; :mod:`~.tracks_seen`) and the own
        track's bend (:mod:`~.bend`)."""
        old_xy, old_h = self.predict(dx, dyaw, degenerate)
        self.reseed_along(len(feet))
        self.scatter.tick()
        xy, h = self.poses()
        ll = motion_loglik(old_xy, old_h, xy, h, dx, dy, dyaw, self.mcfg)
        if self.mcfg.dead_end_term:
            stopped = self.map.at_dead_end(self.edge, self.frac, self.dirn * (1 if dx >= 0 else -1))
            ll += dead_end_loglik(old_xy, old_h, xy, stopped, dx, self.noise(dx, degenerate))
        held = None if seen is None else self.held.fill(seen, dx)
        self.view = SceneView(feet, sigma, held, bend, self.spread)
        weight = scene_weight(dx, self.mcfg.scene_full_m, self.heading is None)
        cfgs = (self.mcfg, self.tcfg, self.bcfg)
        ll += weight * self.view.loglik(self.map, self.edge, self.frac, self.dirn, xy, h, cfgs)
        # a standing receiver's fixes share one bias: a fix weighs as its scan's scene does,
        # down to the floor
        still = max(weight, self.mcfg.gnss_still_share)
        if fix is not None and self.mcfg.gnss_tau_s > 0 and len(fix) > 2:
            ll += still * self.memory.loglik(xy, fix[0], fix[1], fix[2])
        elif fix is not None:
            extra = (
                0.0
                if self.heading is None
                else self.scatter.extra(fix[0], fix[1], self.xy, self.heading)
            )
            ll += still * gnss_loglik(xy, fix[0], fix[1], self.mcfg, h, extra)
        self.logw += ll
        self.logw -= self.logw.max()
        est, recovered = self.estimate(), False
        if fix is not None and self.check_fix(est.xy, fix):
            est, recovered = self.estimate(), True
        est.recovered = recovered
        self.spread, self.xy, self.heading = est.spread_m, est.xy, est.heading
        self._resample_if_needed()
        # hops only where something will weigh them: the scene's new share, or a fix
        self._hop(abs(dx) < self.cfg.flip_below_m, 1.0 if fix is not None else weight)
        return est

    def _hop(self, flip: bool = True, share: float = 1.0) -> None:
        """Offer ``share`` x ``hop_fraction`` of the particles the same place on a parallel
        track (:mod:`.hop`) after the scan's weights, so that no motion term sees the jump."""
        c, n = self.cfg, len(self.edge)
        rate = c.hop_fraction * share
        if (k := int(self.rng.binomial(n, rate)) if rate > 0 else 0) == 0:
            return
        idx = np.sort(self.rng.choice(n, k, replace=False))
        xy, h = self.poses()
        ok, e, f, d = parallel_hops(
            self.map, xy[idx], h[idx], self.rng, c.hop_min_m, c.hop_max_m, c.hop_flip, flip
        )
        if not len(idx := idx[ok]):
            return
        self.edge[idx], self.frac[idx], self.dirn[idx] = e[ok], f[ok], d[ok]
        self.logw[idx] += np.log(c.hop_weight)
        self.memory.forget(idx)
        moved = self._poses(self.edge[idx], self.frac[idx], self.dirn[idx], self.lat[idx])
        self._cache[0][idx], self._cache[1][idx] = moved

    def weights(self) -> np.ndarray:
        """Normalised weights (N,)."""
        w = np.exp(self.logw - self.logw.max())
        return w / w.sum()

    def estimate(self) -> Estimate:
        """The mode: particles near the heaviest particle of the heaviest edge and direction
        (an edge may hold both at the start), on its track and heading its way, pooled
        (weighted mean)."""
        w = self.weights()
        xy, h = self.poses()
        way = self.edge * 2 + (self.dirn > 0)
        best_way = int(np.argmax(np.bincount(way, w, minlength=2 * len(self.map.edges))))
        best = best_way // 2
        on = np.flatnonzero(way == best_way)
        top = on[np.argmax(w[on])]  # the heaviest particle of that edge and way: always pooled
        centre, hb = xy[top], h[top]
        rel = xy - centre
        across = np.abs(-np.sin(hb) * rel[:, 0] + np.cos(hb) * rel[:, 1])
        # pooled: near along the track, on this track only, travelling the same way
        near = (np.hypot(*rel.T) <= self.cfg.group_radius_m) & (across <= self.cfg.lat_max_m + 0.5)
        near &= np.cos(h - hb) > 0
        near[top] = True
        ws = w[near] / w[near].sum()
        pos = (ws[:, None] * xy[near]).sum(0)
        head = float(np.arctan2((ws * np.sin(h[near])).sum(), (ws * np.cos(h[near])).sum()))
        mean = (w[:, None] * xy).sum(0)
        spread = float(np.sqrt((w * ((xy - mean) ** 2).sum(1)).sum()))
        return Estimate(pos, head, best, spread, float(w[near].sum()), False)

    def _resample_if_needed(self) -> None:
        w = self.weights()
        n = len(w)
        if 1.0 / (w**2).sum() >= self.cfg.resample_ratio * n:
            return
        pos = (self.rng.random() + np.arange(n)) / n
        idx = np.minimum(np.searchsorted(np.cumsum(w), pos), n - 1)
        self.edge, self.frac, self.dirn = self.edge[idx], self.frac[idx], self.dirn[idx]
        self.lat = self.lat[idx]
        self.logw = np.zeros(n)
        self.memory.select(idx)
        if self._cache is not None:
            self._cache = (self._cache[0][idx], self._cache[1][idx])
