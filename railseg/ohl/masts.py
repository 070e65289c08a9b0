"""Masts of the classified tiles: position at the ground, height, lean, station along the track.

A leg is seeded by a group of touching ``CELL_M`` cells (in plan) of mast points beside a track,
at most ``COMPACT_M`` across; a wider group (a portal, its legs joined by the beam) by the
groups its points ``measure.leg_band_m`` above the top of rail form: below the cantilevers and
the beam, so that each leg of a portal is a mast of its own. Its points are then those within
``LEG_RADIUS_M`` of its axis from foot to top (a portal's leg: below its beam), and it is a mast
where it holds a wire (:func:`find_masts`). ALS sees a mast mostly from above: the top's points
fix the axis far better than the few on its sides. The centroid of its top cap (``CAP_M``; a
portal's leg has none) fixes the axis at the top; a line fitted to the centroids of ``SLICE_M``
slices of the points below the cap, each weighted by its points, gives its direction. The lean
is that line's inclination, split along and across the track (degrees; along: towards increasing
station, across: to the left), with its standard error, the larger of the jackknife's over the
slices and the residuals' about the line: the few points on a mast's faces fix its inclination
to a degree or so at 30 points/m², and an exceedance is listed only when the lean exceeds the
limit by twice that. The position is where the axis meets the ground (a low quantile of the
ground points, class 2 or else any point that is neither railway nor mast, in a ring around the
leg), the lean below the cap shrunk towards the vertical by its significance; the height, the
leg's top above it. A leg with fewer than ``MIN_LEAN_POINTS`` points below its cap has no lean
(NaN): it stands upright.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from railseg.features import cell_groups
from railseg.ohl.config import MeasureConfig
from railseg.ohl.frames import TrackFrame, assign

#: edge of the plan cells the legs are grouped by (m)
CELL_M = 0.5
#: thickness of the slices whose centroids the axis is fitted to (m)
SLICE_M = 0.5
#: the fewest points that seed a leg, and the fewest a leg needs in all
MIN_SEED, MIN_POINTS = 2, 3
#: a group of mast points at most this wide in plan (m) is one leg
COMPACT_M = 1.2
#: a leg's top cap: its points this near its highest (m). The aircraft sees the cap whole, the
#: sides only where they face it: the cap's centroid fixes the axis at the top, the sides' slices
#: its lean
CAP_M = 0.3
#: a lean needs this many points below the cap, over this height (m): fewer say nothing
MIN_LEAN_POINTS, MIN_LEAN_SPAN_M = 8, 2.0
NAN = float("nan")
#: the ground ring around a leg (m, in plan)
RING_M = (0.8, 3.0)
#: mast points this near a leg's axis (m, in plan) belong to it, from foot to top: wide
#: enough for a lattice mast's corners (0.25 m out), narrow enough to leave a portal's beam
LEG_RADIUS_M = 0.45
#: a lean this many standard errors from the vertical is trusted in full for the foot position
SHRINK_SIGMAS = 2.0
#: mast points this far from every track centre (m, in plan) seed no leg
MAX_TRACK_M = 12.0
#: a pole with no wire within this (m, in plan) stands where no wire was classified
WIRES_NEAR_M = 20.0


@dataclass
class Mast:
    xyz: np.ndarray  # (3,) at the ground, local coordinates
    height: float  # top above the ground (m)
    lean_along: float  # degrees
    lean_across: float  # degrees
    track: int  # nearest track, -1 if none
    station: float  # along that track (m)
    offset: float  # from its centre line, left positive (m)
    points: int
    lean_sigma: float = float("nan")  # standard error of either lean component (degrees)
    position_sigma: float = float("nan")  # standard error of either foot coordinate (m)

    @property
    def lean(self) -> float:
        """Inclination from the vertical (degrees)."""
        a, c = np.tan(np.radians([self.lean_along, self.lean_across]))
        return float(np.degrees(np.arctan(np.hypot(a, c))))


def _line(c: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least-squares line xy = at0 + slope * z through centroids ``c``."""
    a = np.column_stack([np.ones(len(c)), c[:, 2]]) * np.sqrt(w)[:, None]
    coef, *_ = np.linalg.lstsq(a, c[:, :2] * np.sqrt(w)[:, None], rcond=None)
    return coef[0], coef[1]


def _axis(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, float] | None:
    """A weighted line through slice centroids: its point at z = 0, its direction (dx/dz,
    dy/dz) and the standard error of either direction component, by the jackknife over the
    slices (a slice's few points sit on the faces the aircraft saw, not on the axis, and the
    jackknife sees how far each slice moves the line)."""
    z0 = p[:, 2].min()
    k = np.floor((p[:, 2] - z0) / SLICE_M).astype(int)
    n = np.bincount(k).astype(float)
    use = n > 0
    if use.sum() < 3:
        return None
    c = np.column_stack([np.bincount(k, p[:, j]) for j in range(3)])[use] / n[use, None]
    w = n[use]
    at0, slope = _line(c, w)
    m = len(c)
    jack = np.array([_line(np.delete(c, i, 0), np.delete(w, i))[1] for i in range(m)])
    var = (m - 1) / m * np.sum((jack - jack.mean(axis=0)) ** 2, axis=0)
    r = p[:, :2] - (at0 + np.outer(p[:, 2], slope))
    szz = float(np.sum((p[:, 2] - p[:, 2].mean()) ** 2))
    model = float(np.sum(r * r)) / 2 / max(len(p) - 2, 1) / max(szz, 1e-9)
    return at0, slope, float(np.sqrt(max(var.mean(), model)))


def _leg(
    mast_xyz: np.ndarray, tree: cKDTree, seed: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float] | None:
    """The points of a leg's whole height (those within ``LEG_RADIUS_M`` of its axis in plan)
    and the axis fitted to them: (points, point at z = 0, direction, its standard error). A
    leg with points at too few heights for a line stands upright through their centroid, its
    lean unknown (an infinite error: no lean is reported as an exceedance)."""
    fit = _axis(mast_xyz[seed]) or _upright(mast_xyz[seed])
    idx = seed
    for _ in range(2):
        at0, slope, _ = fit
        centre = at0 + slope * float(np.median(mast_xyz[seed, 2]))
        near = np.asarray(tree.query_ball_point(centre, LEG_RADIUS_M + 1.0), dtype=np.int64)
        p = mast_xyz[near]
        off = p[:, :2] - (at0 + np.outer(p[:, 2], slope))
        idx = near[np.hypot(off[:, 0], off[:, 1]) <= LEG_RADIUS_M]
        if len(idx) < MIN_POINTS:
            return None
        fit = _axis(mast_xyz[idx]) or _upright(mast_xyz[idx])
    return (mast_xyz[idx], *fit)


def _upright(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    return p[:, :2].mean(axis=0), np.zeros(2), float("inf")


def _ground(xy: np.ndarray, ground: np.ndarray, tree: cKDTree | None) -> float:
    if tree is None:
        return float("nan")
    near = np.asarray(tree.query_ball_point(xy, RING_M[1]), dtype=np.int64)
    if len(near) == 0:
        return float("nan")
    d = np.linalg.norm(ground[near, :2] - xy, axis=1)
    z = ground[near[d >= RING_M[0]], 2]
    return float(np.quantile(z, 0.1)) if len(z) >= 3 else float("nan")


def _seeds(xyz: np.ndarray, got: object, cfg: MeasureConfig) -> list[tuple[np.ndarray, float]]:
    """The seed points of each leg, and the height below which its points are its own: a
    compact group of mast points (at most ``COMPACT_M`` across in plan) is one leg whatever its
    height (all its points); a wider one (a portal with its beam) is split into its legs by the
    points ``measure.leg_band_m`` above the rail alone, each leg's own below the lowest point
    of the beam (a point of the group farther than ``COMPACT_M`` from every leg)."""
    near = np.flatnonzero(got.track >= 0)
    up = got.local[:, 2]
    out = []
    for g in (near[k] for k in cell_groups(xyz[near], CELL_M)):
        if np.ptp(xyz[g, :2], axis=0).max() <= COMPACT_M:
            if len(g) >= MIN_SEED:
                out.append((g, np.inf))
            continue
        low = g[(up[g] >= cfg.leg_band_m[0]) & (up[g] <= cfg.leg_band_m[1])]
        legs = [low[k] for k in cell_groups(xyz[low], CELL_M) if len(k) >= MIN_SEED]
        if not legs:
            continue
        centres = np.array([xyz[k, :2].mean(axis=0) for k in legs])
        d, _ = cKDTree(centres).query(xyz[g, :2])
        beam = g[d > COMPACT_M]
        below = float(xyz[beam, 2].min()) if len(beam) else np.inf
        out += [(k, below) for k in legs]
    return out


def _holds_wire(base: np.ndarray, wire_tree: cKDTree | None, reach: float) -> bool:
    """Whether a mast at ``base`` may hold a wire: a contact or catenary wire passes within
    ``reach`` of it in plan, or none passes within ``WIRES_NEAR_M`` (where no wire was
    classified the points cannot tell a mast from a post: it is kept)."""
    if wire_tree is None:
        return True
    d, _ = wire_tree.query(base, distance_upper_bound=WIRES_NEAR_M)
    return bool(d <= reach or not np.isfinite(d))


def find_masts(
    mast_xyz: np.ndarray,
    ground: np.ndarray,
    frames: list[TrackFrame],
    cfg: MeasureConfig,
    wires: np.ndarray | None = None,
) -> list[Mast]:
    """Every mast leg beside the tracks (module docstring): at least ``measure.mast_reach_m[0]``
    from the nearest track's centre, and (when ``wires``, the contact and catenary wire points,
    are given) a portal's leg or within ``measure.mast_reach_m[1]`` of a wire in plan
    (:func:`_holds_wire`): a mast holds its wire within the reach of its cantilever, a lamp
    post or a signal farther out holds none. A mast of a track the rails did not show still
    holds its wire."""
    lo, hi = cfg.mast_reach_m
    got = assign(mast_xyz, frames, MAX_TRACK_M)
    wire_tree = cKDTree(wires[:, :2]) if wires is not None and len(wires) else None
    gtree = cKDTree(ground[:, :2]) if len(ground) else None
    mtree = cKDTree(mast_xyz[:, :2])
    masts = []
    for idx, below in _seeds(mast_xyz, got, cfg):
        leg = _leg(mast_xyz, mtree, idx)
        if leg is None:
            continue
        pts, at0, slope, sigma = leg
        top = float(pts[:, 2].max())
        if (pts[:, 2] < below).sum() >= MIN_POINTS:
            pts = pts[pts[:, 2] < below]
        else:
            below = np.inf
        zg = _ground(at0 + slope * float(pts[:, 2].min()), ground, gtree)
        if not np.isfinite(zg):
            zg = float(pts[:, 2].min())
        cap, sides = pts[pts[:, 2] >= top - CAP_M], pts[pts[:, 2] < top - CAP_M]
        if np.isfinite(below):  # a portal's leg: the beam on it is no cap
            cap, sides = pts[:0], pts
        fit = _axis(sides) if len(sides) >= MIN_LEAN_POINTS else None
        if fit is not None:
            at0, slope, sigma = fit
        known = fit is not None and np.ptp(sides[:, 2]) >= MIN_LEAN_SPAN_M
        if not known:  # too few side points for a lean: upright through the points
            at0, slope, sigma = _upright(pts)
        zbar = float(pts[:, 2].mean())
        anchor = at0 + slope * zbar
        if len(cap) >= 3:
            anchor, zbar = cap[:, :2].mean(axis=0), float(cap[:, 2].mean())
        # below the anchor the lean is trusted in proportion to its significance (shrunk
        # towards the vertical)
        tan = float(np.hypot(*slope))
        shrink = max(0.0, 1.0 - (SHRINK_SIGMAS * sigma / max(tan, 1e-12)) ** 2)
        base = anchor + shrink * slope * (zg - zbar)
        r = pts[:, :2] - (at0 + np.outer(pts[:, 2], slope))
        centre_var = float(np.mean(np.sum(r * r, axis=1))) / 2 / len(pts)
        lean_part = shrink * sigma * (zg - zbar) if shrink > 0 else 0.0
        pos_sigma = float(np.sqrt(centre_var + lean_part**2))
        i = int(np.bincount(got.track[idx]).argmax())
        f = frames[i]
        k = int(np.median(got.station[idx]))
        rel = np.array([*base, zg]) - f.a[k]
        t2 = f.t[k, :2] / max(np.linalg.norm(f.t[k, :2]), 1e-12)
        n2 = np.array([-t2[1], t2[0]])
        offset = float(rel[:2] @ n2)
        if abs(offset) < lo:
            continue  # inside the track's structure gauge: no mast stands there
        if np.isinf(below) and not _holds_wire(base, wire_tree, hi):
            continue  # holds no wire: a lamp post, a signal, a tree
        masts.append(
            Mast(
                np.array([*base, zg]),
                top - zg,
                float(np.degrees(np.arctan(slope @ t2))) if known else NAN,
                float(np.degrees(np.arctan(slope @ n2))) if known else NAN,
                i,
                float(f.s[k] + rel[:2] @ t2),
                offset,
                len(pts),
                float(np.degrees(np.arctan(sigma))) if known else NAN,
                pos_sigma,
            )
        )
    return sorted(masts, key=lambda m: (m.track, m.station))
