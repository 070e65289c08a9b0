"""The measurement model of the rail filter (:mod:`railseg.localization.mcl`), as log weights.

(a) motion term: the unconstrained new position (old pose plus the odometry's motion) against
the graph-constrained one, and the odometry's heading change against the graph's, both under a
Cauchy (robust) weight; (b) landmark term: detections (sensor frame) into each particle's frame,
matched to the nearest map pole, ``d = min(||f_map - f_det||, tau)``, Gaussian weighting with
the detection's sigma and the map's own error added; (c) GNSS: Gaussian in the distance to a
good fix, its std inflated by ``gnss_bias_m`` (receivers drift by decimetres to metres) and by
the observed scatter of the recent fixes (:class:`GnssScatter`: multipath at stations moves fixes
by metres while they report decimetres).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field
from scipy.spatial import cKDTree

from railseg.section import Section


class MeasureConfig(Section):
    motion_scale_m: float = Field(0.3, gt=0, description="Cauchy scale of the position term (m)")
    heading_scale_rad: float = Field(0.01, gt=0, description="Cauchy scale of the heading term")
    tau_m: float = Field(1.0, gt=0, description="landmark rejection threshold tau (m)")
    tau_spread: float = Field(
        0.5, ge=0, description="tau grows to this times the particle spread (initialisation)"
    )
    tau_max_m: float = Field(4.0, gt=0, description="largest tau while the particles spread (m)")
    tau_variance: float = Field(
        0.25,
        ge=0,
        description="while tau is widened, this times it is added as a std to the landmark "
        "variance (the particles' own uncertainty; 0: off)",
    )
    map_sigma_m: float = Field(0.25, ge=0, description="std of map pole positions (m)")
    landmark_temper: float = Field(
        0.4, gt=0, le=1, description="power on the landmark likelihood (correlated detections)"
    )
    scene_full_m: float = Field(
        0.0,
        ge=0,
        description="the scene terms (poles, tracks seen, bend) weigh fully from this motion a "
        "scan (m), in proportion below it: a standing train sees one scene (0: always fully)",
    )
    gnss_bias_m: float = Field(2.0, ge=0, description="added to a fix's std (m)")
    gnss_still_share: float = Field(
        0.05,
        ge=0,
        le=1,
        description="least share of a fix's term while the scene terms weigh less (a standing "
        "train's fixes share one bias)",
    )
    gnss_max_std_m: float = Field(3.0, gt=0, description="fixes with a larger std are not used")
    gnss_interval_s: float = Field(
        1.0, ge=0, description="least time between fixes used (their errors correlate)"
    )
    gnss_dense_spread_m: float = Field(
        3.0, gt=0, description="while the particles spread wider, every fix is used (m)"
    )
    gnss_scatter_scans: int = Field(
        100, ge=0, description="scans over which the scatter of fixes is measured (0: off)"
    )
    gnss_scatter_gain: float = Field(
        0.0, ge=0, description="cross-track variance added per unit of excess scatter variance"
    )
    gnss_tau_s: float = Field(
        0.0, ge=0, description="correlation time of the fixes' bias (s; 0: fixes independent)"
    )
    start_std_m: float = Field(
        10.0, gt=0, description="std of a start given by hand (replay --start LAT,LON, m)"
    )
    dead_end_term: bool = Field(
        True,
        description="weigh the distance a particle stopped at a dead end falls short of the "
        "odometry's motion, with the motion noise",
    )


def _cauchy(r: np.ndarray, scale: float) -> np.ndarray:
    return -np.log1p((r / scale) ** 2)


def motion_loglik(
    old_xy: np.ndarray,
    old_h: np.ndarray,
    xy: np.ndarray,
    h: np.ndarray,
    dx: float,
    dy: float,
    dyaw: float,
    cfg: MeasureConfig,
) -> np.ndarray:
    """(a) per particle: the cross-track part of the constrained-vs-unconstrained position
    difference (the along-track part is the motion noise itself), and the heading change."""
    c, s = np.cos(old_h), np.sin(old_h)
    free = old_xy + np.column_stack([c * dx - s * dy, s * dx + c * dy])
    diff = xy - free
    cross = -s * diff[:, 0] + c * diff[:, 1]
    dh = np.angle(np.exp(1j * (h - old_h - dyaw)))
    return _cauchy(cross, cfg.motion_scale_m) + _cauchy(dh, cfg.heading_scale_rad)


def dead_end_loglik(
    old_xy: np.ndarray,
    old_h: np.ndarray,
    xy: np.ndarray,
    stopped: np.ndarray,
    dx: float,
    sigma: float,
) -> np.ndarray:
    """(a') per particle: where it ``stopped`` at a dead end, -s^2 / (2 sigma^2) for the
    distance s (m) by which its move along its old heading falls short of the odometry's
    ``dx`` (``sigma``: the motion noise of the scan); 0 elsewhere. The along-track part of the
    motion term is the motion noise itself, but a particle held at the end of the mapped rails
    while the train moves on is not where the train is: without this term the particles
    behind a trip's start pile up at the map's end and outweigh those that follow the train."""
    out = np.zeros(len(xy))
    if not stopped.any():
        return out
    step = xy[stopped] - old_xy[stopped]
    moved = np.cos(old_h[stopped]) * step[:, 0] + np.sin(old_h[stopped]) * step[:, 1]
    short = abs(dx) - np.abs(moved)
    out[stopped] = -(np.maximum(short, 0.0) ** 2) / (2.0 * sigma**2)
    return out


def landmark_loglik(
    xy: np.ndarray,
    h: np.ndarray,
    feet: np.ndarray,
    sigma: np.ndarray,
    poles: np.ndarray,
    cfg: MeasureConfig,
    spread: float = 0.0,
    tree: cKDTree | None = None,
) -> np.ndarray:
    """(b) per particle: sum over detections of -d^2 / (2 s^2), d = min(nearest pole, tau);
    tau is ``tau_m``, or up to ``tau_max_m`` while the particles spread (``spread``, m), and
    then ``s^2`` also holds ``(tau_variance x tau)^2``: a pole seen while the particles spread
    over metres pulls them as far as their spread, not to within the map's 0.25 m."""
    tau = float(np.clip(cfg.tau_spread * spread, cfg.tau_m, max(cfg.tau_m, cfg.tau_max_m)))
    widened = (cfg.tau_variance * tau) ** 2 if tau > cfg.tau_m else 0.0
    n, p = len(xy), len(feet)
    if p == 0 or len(poles) == 0:
        return np.zeros(n)
    tree = tree or cKDTree(poles)
    c, s = np.cos(h)[:, None], np.sin(h)[:, None]
    wx = xy[:, 0, None] + c * feet[None, :, 0] - s * feet[None, :, 1]
    wy = xy[:, 1, None] + s * feet[None, :, 0] + c * feet[None, :, 1]
    d, _ = tree.query(np.column_stack([wx.ravel(), wy.ravel()]), k=1, distance_upper_bound=tau)
    d = np.minimum(d, tau).reshape(n, p)
    var = sigma[None, :] ** 2 + cfg.map_sigma_m**2 + widened
    return -cfg.landmark_temper * (d**2 / (2.0 * var)).sum(1)


def gnss_loglik(
    xy: np.ndarray,
    fix_xy: np.ndarray,
    std: float,
    cfg: MeasureConfig,
    h: np.ndarray | None = None,
    extra: float = 0.0,
) -> np.ndarray:
    """(c) per particle: Gaussian in the distance to the fix, std inflated by the bias; with the
    particles' headings ``h``, the cross-track part's variance also by ``extra`` (m^2)."""
    var = std**2 + cfg.gnss_bias_m**2
    d = xy - fix_xy
    if h is None or extra <= 0.0:
        return -(d**2).sum(1) / (2.0 * var)
    across = -np.sin(h) * d[:, 0] + np.cos(h) * d[:, 1]
    return -(d**2).sum(1) / (2.0 * var) + across**2 * extra / (2.0 * var * (var + extra))


class GnssScatter:
    """The scatter across the track of recent fixes, whichever of two parallel tracks holds the
    train.

    Each fix's offset across the track from the last estimate (its position and heading) is kept
    for ``gnss_scatter_scans`` scans. Parallel tracks differ by a constant offset, and travel
    along the track moves no fix across it, so the variance of these offsets is the receiver's
    own, whatever the track or the odometry's scale. Its excess over the fix's reported variance,
    times ``gnss_scatter_gain`` (fixes within the multipath's correlation time are not
    independent), is added to the variance of the fix's cross-track part: a fix that scatters by
    metres must not decide between tracks 4-5 m apart.
    """

    def __init__(self, cfg: MeasureConfig) -> None:
        self.cfg = cfg
        self.scan = 0
        self.kept: list[tuple[int, float]] = []

    def tick(self) -> None:
        """One scan has passed."""
        self.scan += 1

    def extra(self, fix_xy: np.ndarray, std: float, ref_xy: np.ndarray, ref_h: float) -> float:
        """Add a fix; the variance (m^2) to add to its cross-track term."""
        if self.cfg.gnss_scatter_scans == 0 or self.cfg.gnss_scatter_gain == 0:
            return 0.0  # off: nothing to keep
        d = np.asarray(fix_xy, float) - ref_xy
        self.kept = [(k, a) for k, a in self.kept if self.scan - k < self.cfg.gnss_scatter_scans]
        self.kept.append((self.scan, float(-np.sin(ref_h) * d[0] + np.cos(ref_h) * d[1])))
        if len(self.kept) < 3:
            return 0.0
        scatter = float(np.var([a for _, a in self.kept], ddof=1))
        return self.cfg.gnss_scatter_gain * max(scatter - std**2, 0.0)


class GnssMemory:
    """Fixes whose errors correlate over ``gnss_tau_s``: each particle carries its own estimate
    of the receiver's bias (a Kalman filter per particle, Rao-Blackwellised), and each fix is
    weighed against the particle's position plus that bias.

    A fix is ``xy + bias + noise``: the noise white with the fix's std, the bias a Gauss-Markov
    process of std ``b = gnss_bias_m`` and correlation time ``tau``. Per particle the bias has a
    mean ``m`` (2,) and a variance ``P`` (each axis); between fixes ``dt`` apart
    ``m <- rho m``, ``P <- rho^2 P + (1 - rho^2) b^2`` with ``rho = exp(-dt / tau)``; the fix's
    error ``e = fix - xy`` has the density N(m, P + std^2), then the Kalman update. A particle
    off by ``d`` pays for it once per correlation time, not once per fix: twenty fixes of one
    multipath excursion count as a few. A particle without a history (the first fix, drawn
    anew, moved to another track) starts at ``m = 0, P = b^2``: the independent fix's density.
    """

    def __init__(self, cfg: MeasureConfig, n: int) -> None:
        self.cfg = cfg
        self.m = np.zeros((n, 2))
        self.p = np.full(n, cfg.gnss_bias_m**2)
        self.t: float | None = None

    def loglik(self, xy: np.ndarray, fix_xy: np.ndarray, std: float, t: float) -> np.ndarray:
        """Log density of the fix at time ``t`` per particle; updates each particle's bias."""
        b2 = self.cfg.gnss_bias_m**2
        if self.t is not None:
            rho = float(np.exp(-max(t - self.t, 0.0) / self.cfg.gnss_tau_s))
            self.m *= rho
            self.p = rho**2 * self.p + (1.0 - rho**2) * b2
        self.t = t
        e = np.asarray(fix_xy, float) - xy - self.m
        s = np.maximum(self.p + std**2, 1e-6)
        k = self.p / s
        self.m += k[:, None] * e
        self.p = (1.0 - k) * self.p
        return -(e**2).sum(1) / (2.0 * s) - np.log(s)

    def select(self, idx: np.ndarray) -> None:
        """The particles were resampled: ``idx`` are their parents."""
        self.m, self.p = self.m[idx], self.p[idx]

    def forget(self, idx: np.ndarray) -> None:
        """These particles were drawn anew or moved to another track."""
        self.m[idx] = 0.0
        self.p[idx] = self.cfg.gnss_bias_m**2
