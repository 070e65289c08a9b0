"""Which side the neighbouring track is on, as the LiDAR sees it, and the filter's term for it.

On a double-track line the train's own rails lie about ±0.75 m beside the sensor and the other
track's rails 4-5 m to one side. GNSS at a station stop can be biased towards the parallel
track by metres for many seconds, and a ``few``-mast map may hold no landmark there; the rails
themselves still say on which side the other track runs.

Detection (:func:`tracks_in_view`, one deskewed scan in the sensor frame, x forward, y left, a
few milliseconds): the points ``min_along_m``-``max_along_m`` ahead and behind and within
``max_lateral_m`` to the sides; rail-head candidates as the classical rail stage finds them
(:func:`railseg.classical.rails.rail_candidates`: 0.10-0.32 m above the local bed of 1 m
cells); a lateral histogram of their y (``bin_m``, smoothed over three bins); a track centred
at ``c`` scores ``min(H(c - g/2), H(c + g/2))`` with ``g`` the rail head distance
(:func:`head_distance`: the gauge plus a head width of ``classical.rails``; the gauge is the
map's where its way has a ``gauge`` tag, else ``rails.gauge``). On each side, the best centre
between ``min_gap_m`` and ``max_gap_m`` is a seen track when it scores at least ``min_score``
candidate points.

Measurement (:func:`seen_loglik`): for a seen track at offset ``o`` (m, left positive), each
particle's map point ``o`` to its left is snapped to the nearest rail; its distance ``d`` (the
cap where the rail there does not run parallel) gives ``-weight * min(d, cap)^2 / (2 s^2)``.
Bounded by the cap, so that one missed or spurious detection cannot decide; a side missed in
a scan is filled in from the last one seen there while the train has moved less than ``hold_m``
(:class:`SeenHold`: trains and platforms hide the neighbour's rails for seconds). On by
default (0.3, with ``filter.hop_flip`` 0.5; ``weight`` 0: off, the detection not run). Alone
it cannot settle a stop: standing, the other track heading backwards sees the neighbour exactly
as the right one heading forwards; the own track's bend (:mod:`railseg.localization.bend`)
tells those two apart on curves (bench/results/localization.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field
from scipy.ndimage import maximum_filter1d

from railseg.classical.config import RailsConfig
from railseg.classical.rails import rail_candidates
from railseg.localization.hop import PARALLEL_COS, Rails
from railseg.section import Section


class TracksSeenConfig(Section):
    weight: float = Field(
        0.3, ge=0, description="weight of the seen-neighbour term per scan (0: off, no detection)"
    )
    sigma_m: float = Field(0.5, gt=0, description="std of a seen track's offset against the map")
    cap_m: float = Field(1.5, gt=0, description="largest distance counted (bounds the term, m)")
    min_along_m: float = Field(3.0, ge=0, description="nearest points used, ahead and behind (m)")
    max_along_m: float = Field(25.0, gt=0, description="farthest points used (m; curves blur)")
    max_lateral_m: float = Field(9.5, gt=0, description="widest points used to each side (m)")
    max_height_m: float = Field(
        2.5, gt=0, description="points this far above the window's 5 % height are dropped (m)"
    )
    bin_m: float = Field(0.1, gt=0, description="bin of the lateral histogram (m)")
    contrast_m: float = Field(
        0.3, gt=0, description="a rail head's bin is compared with the bins this far beside (m)"
    )
    min_gap_m: float = Field(2.5, gt=0, description="nearest neighbour track looked for (m)")
    max_gap_m: float = Field(8.5, gt=0, description="farthest neighbour track looked for (m)")
    min_score: float = Field(
        12.0, gt=0, description="metres along (1 m cells) of rail heads both rails need, at least"
    )
    hold_m: float = Field(
        30.0, ge=0, description="a side's last seen track is kept until the train moved this far"
    )


@dataclass
class TracksSeen:
    """Tracks beside the train in one scan: offsets (K,) m, left positive, and their scores."""

    offsets: np.ndarray
    scores: np.ndarray
    own_score: float  # the own track's score (its rails at about +-gauge/2)


def _none() -> TracksSeen:
    return TracksSeen(np.zeros(0), np.zeros(0), 0.0)


def own_track(x: np.ndarray, y: np.ndarray, half: float) -> np.ndarray:
    """Coefficients (3,) of the own track's centre ``y = a + b x + c x^2`` in the sensor frame,
    from the rail-head candidates beside it (each implies a centre half a gauge inwards)."""
    near = (np.abs(y) < 2.0 * half) & (np.abs(y) > 0.3 * half)
    x, yc = x[near], y[near] - np.sign(y[near]) * half
    coef = np.array([float(np.median(yc)) if len(yc) else 0.0, 0.0, 0.0])
    if len(x) < 30 or np.ptp(x) < 10.0:
        return coef
    for _ in range(2):  # least squares, then again without the points off the fit
        keep = np.abs(yc - np.polyval(coef[::-1], x)) < 0.25
        if keep.sum() < 30:
            break
        coef = np.polyfit(x[keep], yc[keep], 2)[::-1]
    return coef


def head_distance(rails: RailsConfig, gauge: float | None = None) -> float:
    """Distance (m) between a track's rail-head centres: ``gauge`` (inner faces; None: the
    setting ``rails.gauge``) plus one ``rails.head_width``, to 0.1 mm (gauges are whole mm)."""
    return round((rails.gauge if gauge is None else gauge) + rails.head_width, 4)


def rail_heads(
    pts: np.ndarray,
    min_along: float,
    max_along: float,
    max_lateral: float,
    max_height: float,
    rails: RailsConfig,
) -> np.ndarray:
    """The rail-head candidates (M, >=3) of one scan (N, >=3), sensor frame, ``min_along``-
    ``max_along`` m ahead and behind and within ``max_lateral`` + 1 m to the sides, less what
    stands ``max_height`` above the window's 5 % height (the classical rail stage's test with
    the ``rails`` settings)."""
    ax = np.abs(pts[:, 0])
    win = pts[(ax >= min_along) & (ax <= max_along) & (np.abs(pts[:, 1]) <= max_lateral + 1.0)]
    win = win[np.isfinite(win[:, 2])]  # a NaN height would void the window's percentile
    if len(win) < 10:
        return win[:0]
    win = win[win[:, 2] <= np.percentile(win[:, 2], 5.0) + max_height]
    return win[rail_candidates(np.ascontiguousarray(win[:, :3], np.float64), rails)]


def lateral_scores(
    pts: np.ndarray, cfg: TracksSeenConfig, rails: RailsConfig, head_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Track centres (B,) across the own track (m, left positive) and their scores (B,) for one
    scan (N, >=3): the metres along (1 m cells) holding rail-head candidates at both rails,
    ``head_m`` apart."""
    edges = np.arange(-cfg.max_lateral_m, cfg.max_lateral_m + 0.5 * cfg.bin_m, cfg.bin_m)
    centres = 0.5 * (edges[:-1] + edges[1:])
    cand = rail_heads(
        pts, cfg.min_along_m, cfg.max_along_m, cfg.max_lateral_m, cfg.max_height_m, rails
    )
    if len(cand) == 0:
        return centres, np.zeros(len(centres))
    half = 0.5 * head_m
    y = cand[:, 1] - np.polyval(own_track(cand[:, 0], cand[:, 1], half)[::-1], cand[:, 0])
    nb, nx = len(centres), int(np.ceil(2 * cfg.max_along_m)) + 1
    xb = np.clip(np.floor(cand[:, 0] + cfg.max_along_m).astype(np.int64), 0, nx - 1)
    yb = np.floor((y - edges[0]) / cfg.bin_m).astype(np.int64)
    ok = (yb >= 0) & (yb < nb)
    occ = np.zeros((nx, nb), bool)
    occ[xb[ok], yb[ok]] = True
    occ = maximum_filter1d(occ, 3, axis=1)  # a rail head may straddle two bins
    hist = occ.sum(0).astype(float)  # metres along with a candidate in the bin
    # a rail head is narrow: less what the bins a few decimetres to each side hold (ramps,
    # ballast shoulders and rough ground fill those too)
    off = int(round(cfg.contrast_m / cfg.bin_m))
    pad = np.concatenate([np.zeros(off), hist, np.zeros(off)])
    hist = np.maximum(hist - np.maximum(pad[: -2 * off], pad[2 * off :]), 0.0)
    sh = int(round(half / cfg.bin_m))
    left = np.concatenate([np.zeros(sh), hist[:-sh]])  # H(c - g/2)
    right = np.concatenate([hist[sh:], np.zeros(sh)])  # H(c + g/2)
    return centres, np.minimum(left, right)


def tracks_in_view(
    pts: np.ndarray,
    cfg: TracksSeenConfig,
    rails: RailsConfig | None = None,
    gauge: float | None = None,
) -> TracksSeen:
    """The neighbour tracks seen in one deskewed scan (N, >=3), sensor frame (module doc), for
    the rail settings ``rails`` (default: classical.rails' defaults) and the track's ``gauge``
    (None: ``rails.gauge``)."""
    if len(pts) == 0:
        return _none()
    rails = rails or RailsConfig()
    c, sc = lateral_scores(pts, cfg, rails, head_distance(rails, gauge))
    own = float(sc[np.abs(c) <= 0.5].max(initial=0.0))
    offs, scores = [], []
    for side in (1.0, -1.0):
        on = (side * c >= cfg.min_gap_m) & (side * c <= cfg.max_gap_m)
        if not on.any():
            continue
        j = np.flatnonzero(on)[np.argmax(sc[on])]
        if sc[j] >= cfg.min_score:
            offs.append(float(c[j]))
            scores.append(float(sc[j]))
    return TracksSeen(np.array(offs), np.array(scores), own)


class SeenHold:
    """The last track seen on each side, kept while the train has moved less than ``hold_m``
    (odometry) since: a train passing on the neighbour track, or a platform, hides its rails for
    seconds, but the track is still there; a missed side is filled in from here."""

    def __init__(self, cfg: TracksSeenConfig) -> None:
        self.cfg, self.travel = cfg, 0.0
        self.last: dict[bool, tuple[float, float]] = {}  # left side? -> (offset, travel then)

    def fill(self, offsets: np.ndarray, dx: float) -> np.ndarray:
        """The scan's seen offsets (K,) after a motion of ``dx`` m, plus the held ones."""
        self.travel += abs(dx)
        if self.cfg.hold_m <= 0:
            return offsets
        for o in offsets:
            self.last[bool(o > 0)] = (float(o), self.travel)
        sides = {bool(o > 0) for o in offsets}
        held = [
            o
            for s, (o, t) in self.last.items()
            if s not in sides and self.travel - t <= self.cfg.hold_m
        ]
        return np.concatenate([offsets, held]) if held else offsets


def seen_loglik(
    rails: Rails, xy: np.ndarray, h: np.ndarray, offsets: np.ndarray, cfg: TracksSeenConfig
) -> np.ndarray:
    """Per particle (positions (N, 2), headings (N,)): the log weight of the seen tracks at
    ``offsets`` (K,) m to the left (module docstring)."""
    ll = np.zeros(len(xy))
    if cfg.weight <= 0 or len(offsets) == 0 or len(xy) == 0:
        return ll
    left = np.column_stack([-np.sin(h), np.cos(h)])
    for o in offsets:
        _, _, d, head = rails.nearest(xy + float(o) * left)
        d = np.where(np.abs(np.cos(head - h)) >= PARALLEL_COS, np.minimum(d, cfg.cap_m), cfg.cap_m)
        ll -= cfg.weight * d**2 / (2.0 * cfg.sigma_m**2)
    return ll
