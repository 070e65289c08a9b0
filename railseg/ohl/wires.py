"""The contact wire and the messenger of each track, every metre: height and stagger.

Each wire point is given to the nearest track (in plan, :func:`railseg.ohl.frames.assign`) and
put in that track's frame (:mod:`railseg.ohl.frames`): along, left (the stagger) and up (the
height above the top of rail). At every metre a quadratic in the along-track distance is
fitted to the points within ``measure.window_m`` (twice, dropping points more than 3 robust
deviations off the first fit); the fit's value at the metre is the wire's height and stagger
there. A metre is measured only where a wire point lies within a metre of it and the window
holds ``measure.min_points`` points, on both sides: elsewhere the wire was not found (NaN).
Where two wires hang in the window one above the other (an overlap, :func:`_lowest`), or
hardware labelled as wire hangs over it at a support, the lowest is measured: it is the one
the pantograph touches; where two hang side by side (a crossover's wire crossing the track's,
:func:`_side_by_side`), the metre is not measured, nor is a short stretch whose stagger jumps
away from the wire's on both sides (another track's wire, where this track's was not seen:
:func:`_foreign`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railseg.ohl.config import MeasureConfig
from railseg.ohl.frames import Assignment, TrackFrame

#: the smallest residual scale a fit trims with (m): ALS wire points scatter by 1-3 cm
MIN_SCALE = 0.015
#: two wires whose heights differ by this or more are told apart (m)
GAP_M = 0.08
#: two wires this far apart in plan are told apart (m): a zig-zag moves the wire 1-2 cm a metre
SIDE_GAP_M = 0.12
#: a wire's stagger moves at most this much from one measured metre to the next (m), plus
#: ``JUMP_SLOPE`` a metre of gap between them: a greater jump is another wire
JUMP_M, JUMP_SLOPE = 0.1, 0.03
#: a stretch this short (m) with such a jump at either end is another track's wire crossing
#: this one's track (a crossover's, over the switch): not this track's wire
FOREIGN_M = 15.0


def _powers(x: np.ndarray, deg: int = 2) -> np.ndarray:
    """(N, deg + 1) columns 1, x, x^2 of a polynomial fit in ``x`` (``deg`` at most 2)."""
    return np.column_stack([np.ones_like(x), x, x * x][: deg + 1])


@dataclass
class WireProfile:
    """One wire over one track: per station height and stagger, NaN where not found."""

    height: np.ndarray  # (M,) above the top of rail at the track centre (m)
    stagger: np.ndarray  # (M,) left of the track centre, in plan (m)
    points: np.ndarray  # (M,) wire points within the window

    @property
    def found(self) -> np.ndarray:
        return np.isfinite(self.height)


def _fit(x: np.ndarray, y: np.ndarray) -> float:
    """Value at 0 of a trimmed quadratic fit."""
    a = _powers(x)
    keep = np.ones(len(x), bool)
    coef = np.zeros(3)
    for _ in range(2):
        coef, *_ = np.linalg.lstsq(a[keep], y[keep], rcond=None)
        r = y - a @ coef
        scale = max(1.4826 * float(np.median(np.abs(r[keep]))), MIN_SCALE)
        keep = np.abs(r) <= 3 * scale
        if keep.sum() < 3:
            break
    return float(coef[0])


def _gap(x: np.ndarray, y: np.ndarray, gap: float) -> tuple[np.ndarray, int] | None:
    """Sorted order of the residuals of ``y`` about a quadratic in ``x``, and where their widest
    gap of ``gap`` or more splits them (None if there is none)."""
    a = _powers(x)
    coef, *_ = np.linalg.lstsq(a, y, rcond=None)
    r = y - a @ coef
    order = np.argsort(r)
    gaps = np.diff(r[order])
    if not len(gaps) or gaps.max() < gap:
        return None
    return order, int(np.argmax(gaps)) + 1


def _side_by_side(x: np.ndarray, y: np.ndarray) -> bool:
    """Whether two wires hang side by side in the window (``SIDE_GAP_M`` or more apart in
    plan, three points or more each): where a crossover's wire crosses the track's, or in the
    middle of an overlap. Which one a pantograph follows the points do not say."""
    split = _gap(x, y, SIDE_GAP_M)
    return split is not None and 3 <= split[1] <= len(x) - 3


def _lowest(x: np.ndarray, y: np.ndarray, deg: int) -> np.ndarray:
    """The points of the lowest wire in the window: where two wires hang one above the other
    (an overlap, where the wire leaving the running rises to its anchor) or hardware labelled
    as wire hangs over it (a registration arm at a support), the points below the lowest gap of
    ``GAP_M`` or more, with three points or more under it, in the heights about a first fit
    of degree ``deg``, refitted twice to the points at or below its median residual: a fit
    to all points bends and tilts towards a cluster of hardware points and leaves no gap."""
    a = _powers(x, deg)
    low = np.ones(len(x), bool)
    for _ in range(3):
        coef, *_ = np.linalg.lstsq(a[low], y[low], rcond=None)
        r = y - a @ coef
        low = r <= np.median(r)
        if low.sum() < deg + 2:
            break
    order = np.argsort(r)
    gaps = np.flatnonzero(np.diff(r[order]) >= GAP_M) + 1
    gaps = gaps[gaps >= 3]
    keep = np.ones(len(x), bool)
    if len(gaps):
        keep[order[gaps[0] :]] = False
    return keep


def _foreign(s: np.ndarray, stagger: np.ndarray) -> np.ndarray:
    """(M,) the measured metres on a stretch of under ``FOREIGN_M`` whose stagger jumps (by
    more than ``JUMP_M``) from the metres measured before it and after it."""
    k = np.flatnonzero(np.isfinite(stagger))
    out = np.zeros(len(s), bool)
    if len(k) < 3:
        return out
    gap = np.diff(s[k])
    jump = np.abs(np.diff(stagger[k])) > JUMP_M + JUMP_SLOPE * (gap - 1.0)
    cuts = np.flatnonzero(jump) + 1
    runs = np.split(np.arange(len(k)), cuts)
    for i in range(1, len(runs) - 1):
        r = k[runs[i]]
        if s[r[-1]] - s[r[0]] < FOREIGN_M:
            out[r] = True
    return out


def profile(
    frame: TrackFrame,
    along: np.ndarray,
    left: np.ndarray,
    up: np.ndarray,
    cfg: MeasureConfig,
    deg: int = 1,
) -> WireProfile:
    """The wire's height and stagger at every station of ``frame`` (module docstring;
    ``deg``: of the first fit that tells the lowest wire, :func:`_lowest`)."""
    m = len(frame)
    height, stagger = np.full(m, np.nan), np.full(m, np.nan)
    count = np.zeros(m, int)
    order = np.argsort(along, kind="stable")
    s, lf, hz = along[order], left[order], up[order]
    w = cfg.window_m
    lo = np.searchsorted(s, frame.s - w)
    hi = np.searchsorted(s, frame.s + w)
    near_lo = np.searchsorted(s, frame.s - 1.0)
    near_hi = np.searchsorted(s, frame.s + 1.0)
    mid = np.searchsorted(s, frame.s)
    for k in np.flatnonzero((near_hi > near_lo) & (hi - lo >= cfg.min_points)):
        if mid[k] - lo[k] < 1 or hi[k] - mid[k] < 1:
            continue  # the wire ends here: no fit beyond its last point
        x = s[lo[k] : hi[k]] - frame.s[k]
        low = _lowest(x, hz[lo[k] : hi[k]], deg)
        if _side_by_side(x[low], lf[lo[k] : hi[k]][low]):
            continue
        height[k] = _fit(x[low], hz[lo[k] : hi[k]][low])
        stagger[k] = _fit(x[low], lf[lo[k] : hi[k]][low])
        count[k] = hi[k] - lo[k]
    other = _foreign(frame.s, stagger)
    height[other], stagger[other], count[other] = np.nan, np.nan, 0
    return WireProfile(height, stagger, count)


def track_wires(
    frames: list[TrackFrame],
    got: Assignment,
    band: tuple[float, float],
    cfg: MeasureConfig,
    deg: int = 1,
) -> list[WireProfile]:
    """One :class:`WireProfile` per track from the assigned points whose height is in ``band``
    (``deg``: as for :func:`profile`)."""
    out = []
    for i, f in enumerate(frames):
        sel = (got.track == i) & (got.local[:, 2] >= band[0]) & (got.local[:, 2] <= band[1])
        loc, k = got.local[sel], got.station[sel]
        out.append(profile(f, f.s[k] + loc[:, 0], loc[:, 1], loc[:, 2], cfg, deg))
    return out
