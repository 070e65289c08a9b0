"""Which way the own track bends, as the LiDAR sees it, against the map: the direction of travel.

Standing at a stop on a double track, the right track heading forwards and the other track
heading backwards see the same things beside the train (the neighbour's rails on the same side,
no landmark in a sparse map), and GNSS biased by station multipath may favour either; so may it
favour the right track heading backwards. On a curve they differ: the rails ahead bend towards
the curve's centre, which lies to the left heading one way and to the right heading the other.

Detection (:func:`detect_bend`, one deskewed scan in the sensor frame, x forward, y left): the
rail-head candidates ``min_along_m``-``max_along_m`` ahead and behind and within
``max_lateral_m`` to the sides (:func:`railseg.localization.tracks_seen.rail_heads`); the own
track's centre line ``y = a + b x + c x^2`` fitted to the candidates at about +-half a gauge
from it (each implies a centre half a gauge inwards), over windows growing along the track,
each time keeping the candidates within ``fit_gate_m`` of the last fit (:func:`bend_of`); its
bend ``c`` (half the curvature, 1/m, left positive) and the standard error of ``c``. A fit
over less than ``min_reach_m`` along, or with fewer than ``min_points`` candidates, is no
measurement.

Measurement (:func:`bend_loglik`): each particle's map centre line at the candidates' reach
(points ``s`` metres along its direction of travel, through switches as the filter moves) in
its own frame, the same quadratic fitted to them, and
``-weight * min(r, cap)^2 / 2`` with ``r = (c_seen - c_map) / sqrt(se^2 + sigma^2)``; ``sigma``
covers the map's own meander (decimetres over tens of metres). Bounded by ``cap``, so that a
wrong fit cannot decide; on straight track every particle gets the same weight. Particles
within ``switch_m`` of a map switch get nothing: there the rails of both legs are in view and
the map's leg ahead is a guess. On by default (0.3; ``weight`` 0: off, the detection not run).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from pydantic import Field
from scipy.ndimage import maximum_filter1d

from railseg.classical.config import RailsConfig
from railseg.localization.hop import Mover
from railseg.localization.tracks_seen import head_distance, rail_heads
from railseg.section import Section

REACH_POINTS = 5  # map points per particle over the candidates' reach
NEAR_M = 15.0  # the first fit: candidates this near along (m)


class Track(Mover, Protocol):
    """What the term needs of a map (:class:`railseg.localization.railmap.RailMap`); its
    ``switches`` (S, 2), where it has them, mark where the term is left out."""

    def pose(
        self, edge: np.ndarray, frac: np.ndarray, direction: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Position (K, 2) and heading (K,)."""
        ...


class BendConfig(Section):
    weight: float = Field(0.3, ge=0, description="weight of the bend term per scan (0: off)")
    sigma: float = Field(1.5e-4, gt=0, description="std of the map's bend c (1/m; meander)")
    cap: float = Field(3.0, gt=0, description="largest normalised residual counted (bounds it)")
    min_along_m: float = Field(3.0, ge=0, description="nearest candidates used, ahead/behind (m)")
    max_along_m: float = Field(40.0, gt=0, description="farthest candidates used (m)")
    max_lateral_m: float = Field(4.0, gt=0, description="widest candidates used to each side (m)")
    max_height_m: float = Field(
        2.5, gt=0, description="points this far above the window's 5 % height are dropped (m)"
    )
    fit_gate_m: float = Field(0.15, gt=0, description="candidates farther off a fit are dropped")
    min_points: int = Field(40, ge=5, description="fewest candidates of a fit")
    min_reach_m: float = Field(12.0, gt=0, description="least extent along of a fit's candidates")
    switch_m: float = Field(
        80.0, ge=0, description="particles this near a map switch get no bend term (m)"
    )


@dataclass
class Bend:
    """The own track's bend in one scan: ``c`` of ``y = a + b x + c x^2`` (1/m), its standard
    error, and the extent along (m) of the candidates it was fitted to."""

    c: float
    se: float
    x0: float
    x1: float


def _fit(x: np.ndarray, y: np.ndarray, deg: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares polynomial ``y = a + b x (+ c x^2)``: coefficients (3,) and covariance."""
    design = np.column_stack([x**i for i in range(deg + 1)])
    sol, *_ = np.linalg.lstsq(design, y, rcond=None)
    s2 = float(((y - design @ sol) ** 2).sum()) / max(len(x) - deg - 1, 1)
    coef, cov = np.zeros(3), np.zeros((3, 3))
    coef[: deg + 1], cov[: deg + 1, : deg + 1] = sol, s2 * np.linalg.pinv(design.T @ design)
    return coef, cov


def _paired_centre(
    x: np.ndarray, y: np.ndarray, half: float, bin_m: float = 0.05, min_cells: int = 3
) -> float | None:
    """The own track's centre offset (m) within ``NEAR_M`` along: the offset within 1 m of the
    sensor whose two rails (+-``half``) both hold candidates in the most 1 m cells along (a
    ballast shoulder or a kerb is one line, not a pair); None below ``min_cells``."""
    near = (np.abs(x) <= NEAR_M) & (np.abs(y) <= 1.0 + half + 0.1)
    offs = np.arange(-1.0, 1.0 + 1e-9, bin_m)
    if not near.any():
        return None
    xc = np.floor(x[near]).astype(np.int64)
    xc -= xc.min()
    nb = int(round(2 * (1.0 + half + 0.1) / bin_m)) + 1
    yb = np.clip(np.round((y[near] + 1.0 + half + 0.1) / bin_m).astype(np.int64), 0, nb - 1)
    occ = np.zeros((int(xc.max()) + 1, nb), bool)
    occ[xc, yb] = True
    occ = maximum_filter1d(occ, 3, axis=1)  # a rail head may straddle two bins
    hist = occ.sum(0)

    def at(v: np.ndarray) -> np.ndarray:
        return hist[np.clip(np.round((v + 1.0 + half + 0.1) / bin_m).astype(np.int64), 0, nb - 1)]

    score = np.minimum(at(offs - half), at(offs + half))
    best = int(np.argmax(score))
    return float(offs[best]) if score[best] >= min_cells else None


def bend_of(cand: np.ndarray, cfg: BendConfig, head_m: float) -> Bend | None:
    """The bend of the own track from rail-head candidates (M, >=2), sensor frame: the centre
    line started at the best pair of rails within ``NEAR_M`` along, then fitted over windows
    growing by 5 m to ``max_along_m``, each time to the candidates about the last fit (tight
    curves carry the far rails off +-half a gauge of a straight line); a line until the kept
    candidates reach ``min_reach_m`` along, then a parabola."""
    if len(cand) < cfg.min_points:
        return None
    x, y, half = cand[:, 0], cand[:, 1], 0.5 * head_m
    centre = _paired_centre(x, y, half)
    if centre is None:
        return None
    coef = np.array([centre, 0.0, 0.0])
    cov, keep = np.zeros((3, 3)), np.zeros(len(x), bool)
    for reach in [*np.arange(NEAR_M, cfg.max_along_m, 5.0), cfg.max_along_m]:
        r = y - np.polyval(coef[::-1], x)
        yc = y - np.sign(r) * half  # the centre each candidate implies
        keep = (np.abs(x) <= reach) & (np.abs(r) < 2.0 * half) & (np.abs(r) > 0.3 * half)
        keep &= np.abs(yc - np.polyval(coef[::-1], x)) < cfg.fit_gate_m
        if keep.sum() < 10:
            return None
        coef, cov = _fit(x[keep], yc[keep], 2 if np.ptp(x[keep]) >= cfg.min_reach_m else 1)
    if keep.sum() < cfg.min_points or np.ptp(x[keep]) < cfg.min_reach_m:
        return None
    return Bend(
        float(coef[2]),
        float(np.sqrt(max(cov[2, 2], 0.0))),
        float(x[keep].min()),
        float(x[keep].max()),
    )


def detect_bend(
    pts: np.ndarray, cfg: BendConfig, rails: RailsConfig | None = None, gauge: float | None = None
) -> Bend | None:
    """The own track's bend in one deskewed scan (N, >=3), sensor frame (module docstring), for
    the rail settings ``rails`` (default: classical.rails' defaults) and the track's ``gauge``
    (None: ``rails.gauge``)."""
    if len(pts) == 0:
        return None
    rails = rails or RailsConfig()
    cand = rail_heads(
        pts, cfg.min_along_m, cfg.max_along_m, cfg.max_lateral_m, cfg.max_height_m, rails
    )
    return bend_of(cand, cfg, head_distance(rails, gauge))


def map_bend(
    railmap: Track,
    edge: np.ndarray,
    frac: np.ndarray,
    dirn: np.ndarray,
    h: np.ndarray,
    x0: float,
    x1: float,
) -> np.ndarray:
    """Per particle, the bend ``c`` of its map centre line over ``x0``-``x1`` m along its
    direction of travel, in the frame of its heading ``h``."""
    origin = railmap.pose(edge, frac)[0]
    c, s = np.cos(h), np.sin(h)
    u, v = [], []
    for d in np.linspace(x0, x1, REACH_POINTS):
        e, f, _ = railmap.move(edge, frac, dirn, float(d), np.random.default_rng(0))
        rel = railmap.pose(e, f)[0] - origin
        u.append(c * rel[:, 0] + s * rel[:, 1])
        v.append(-s * rel[:, 0] + c * rel[:, 1])
    u, v = np.array(u), np.array(v)  # (REACH_POINTS, N)
    # per particle least squares v = a + b u + c u^2 (normal equations, 3 x 3 each)
    powers = np.stack([np.ones_like(u), u, u * u])  # (3, P, N)
    gram = np.einsum("ipn,jpn->nij", powers, powers)
    rhs = np.einsum("ipn,pn->ni", powers, v)
    ok = np.abs(np.linalg.det(gram)) > 1e-9
    gram[~ok] = np.eye(3)
    return np.where(ok, np.linalg.solve(gram, rhs[..., None])[:, 2, 0], 0.0)


def bend_loglik(
    railmap: Track,
    edge: np.ndarray,
    frac: np.ndarray,
    dirn: np.ndarray,
    h: np.ndarray,
    bend: Bend | None,
    cfg: BendConfig,
) -> np.ndarray:
    """Per particle: the log weight of the seen bend (module docstring)."""
    ll = np.zeros(len(edge))
    if bend is None or cfg.weight <= 0 or len(edge) == 0:
        return ll
    r = (bend.c - map_bend(railmap, edge, frac, dirn, h, bend.x0, bend.x1)) / np.hypot(
        bend.se, cfg.sigma
    )
    ll -= cfg.weight * np.minimum(np.abs(r), cfg.cap) ** 2 / 2.0
    switches = np.asarray(getattr(railmap, "switches", np.zeros((0, 2))), float).reshape(-1, 2)
    if len(switches):  # beside a switch the rails of both legs are in view, and either leg ahead
        xy = railmap.pose(edge, frac)[0]
        near = np.linalg.norm(xy[:, None] - switches[None], axis=2).min(1) < cfg.switch_m
        ll[near] = 0.0
    return ll
