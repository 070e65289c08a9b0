"""Tracks of the classified rails, and the frame every metre along each.

The tracks are found by the rules' own track finder (gauge-paired rail lines,
:func:`railseg.classical.rails.detect_tracks`) run on the points classified rail. Every metre
of a track gets a frame: ``t``, the unit tangent; ``c``, the horizontal unit normal to the left;
``u``, the vertical. A point ``p`` then lies ``(p - a) . c`` left of the track centre ``a`` (the
stagger of a wire, measured in plan, square to the track) and ``(p - a) . u`` above the top of
rail at the track centre (its height), as a surveyor's plumb line measures them. On canted
track a measuring train's pantograph tilts with the vehicle; its figures differ from these by
the cant's tilt (the height by at most ``stagger x cant / 1.5 m``, 4 cm at 150 mm cant).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import median_filter
from scipy.spatial import cKDTree

from railseg.classical.rails import detect_tracks
from railseg.classical.rails_config import RailsConfig
from railseg.classical.tracks import Track
from railseg.ohl.config import MeasureConfig

#: rail points this near a rail line (m, in plan) are on its head
HEAD_M = 0.05
#: the head's top: this quantile of its points' heights about their line along the track
TOP_QUANTILE = 0.9
#: rail points this far along the track (m, either way) count for a station's top of rail. At
#: 10 points/m2 the heads hold a few points a metre, most of them mixed with the foot and the
#: ballast below (a footprint of decimetres over a head of 7 cm): the top needs tens of them
POOL_M = 12.0
#: stations of the running median that smooths the top of rail
TOP_SMOOTH = 9
#: rail points this near the track centre (m, in plan), within a metre along, put a station
#: in switches and crossings: a blade, a frog or another track's rail between its own rails
SWITCH_INNER_M = 0.5
#: and this many of them (a stray point or two is noise)
SWITCH_POINTS = 3
#: the zone reaches this far beyond them (m, either way): the wires over a turnout cross and
#: change tracks some metres from its rails' crossing
SWITCH_PAD_M = 10.0


@dataclass
class TrackFrame:
    """One track: stations every metre, centre at rail-top level, the axes of each."""

    s: np.ndarray  # (M,) station along the track (m)
    a: np.ndarray  # (M, 3) track centre at the top of rail
    t: np.ndarray  # (M, 3) unit tangent
    c: np.ndarray  # (M, 3) horizontal unit normal, to the left
    u: np.ndarray  # (M, 3) the vertical
    gauge: float = float("nan")
    #: (M,) stations in switches and crossings (:func:`switch_zone`); none unless set
    switch: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.switch is None:
            self.switch = np.zeros(len(self.s), bool)

    def __len__(self) -> int:
        return len(self.s)

    def local(self, p: np.ndarray, k: np.ndarray) -> np.ndarray:
        """(along, left, up) of points ``p`` relative to stations ``k``."""
        d = p - self.a[k]
        return np.column_stack(
            [
                np.einsum("ij,ij->i", d, self.t[k]),
                np.einsum("ij,ij->i", d, self.c[k]),
                np.einsum("ij,ij->i", d, self.u[k]),
            ]
        )


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)


def _stations(line: np.ndarray) -> np.ndarray:
    """(M,) the distance in plan along a polyline to each of its vertices (m)."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(line[:, :2], axis=0), axis=1))])


def frame_of(track: Track) -> TrackFrame:
    """The frame of a fitted track (module docstring)."""
    a = track.axis
    s = _stations(a)
    t = _unit(np.gradient(a, axis=0))
    h = _unit(t[:, :2])
    c = np.column_stack([-h[:, 1], h[:, 0], np.zeros(len(a))])
    u = np.tile([0.0, 0.0, 1.0], (len(a), 1))
    return TrackFrame(s, a, t, c, u, float(track.gauge))


def _head(line: np.ndarray, s: np.ndarray, tangent: np.ndarray, rail_xyz: np.ndarray) -> np.ndarray:
    """(K, 2) along and z of the rail points within ``HEAD_M`` of one rail line (in plan),
    sorted along it; along: the station ``s`` of the nearest line vertex plus the offset
    along it."""
    step = float(np.max(np.diff(s))) if len(s) > 1 else 1.0
    d, k = cKDTree(line[:, :2]).query(rail_xyz[:, :2], distance_upper_bound=step + HEAD_M)
    ok = np.isfinite(d)
    k, p = k[ok], rail_xyz[ok]
    off = p[:, :2] - line[k, :2]
    lat = np.abs(off[:, 0] * tangent[k, 1] - off[:, 1] * tangent[k, 0])
    along = s[k] + off[:, 0] * tangent[k, 0] + off[:, 1] * tangent[k, 1]
    keep = lat <= HEAD_M
    order = np.argsort(along[keep], kind="stable")
    return np.column_stack([along[keep][order], p[keep, 2][order]])


def _top(head: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(M,) the head's top at stations ``s``: a line fitted to the head points within
    ``POOL_M`` (the grade), raised by the ``TOP_QUANTILE`` of their residuals; NaN with fewer
    than three."""
    z = np.full(len(s), np.nan)
    lo = np.searchsorted(head[:, 0], s - POOL_M)
    hi = np.searchsorted(head[:, 0], s + POOL_M)
    for k in np.flatnonzero(hi - lo >= 3):
        x, y = head[lo[k] : hi[k], 0] - s[k], head[lo[k] : hi[k], 1]
        a = np.column_stack([np.ones_like(x), x])
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        z[k] = coef[0] + np.quantile(y - a @ coef, TOP_QUANTILE)
    return z


def rail_top(track: Track, rail_xyz: np.ndarray) -> np.ndarray:
    """(M,) top of rail at each station: the mean over both rails of :func:`_top` of their
    head points (within ``HEAD_M`` of the rail line in plan), then a running median over
    ``TOP_SMOOTH`` stations. The tracker's own rail heights follow any rail point near the
    line (a frog's, a check rail's, a web's), which drags them down by centimetres where the
    track splits; the head's top is the highest surface."""
    tops = []
    for line in (track.left, track.right):
        s = _stations(line)
        tops.append(_top(_head(line, s, track.tangent, rail_xyz), s))
    both = np.column_stack(tops)
    n = np.isfinite(both).sum(axis=1)
    z = np.where(n > 0, np.nansum(both, axis=1) / np.maximum(n, 1), np.nan)
    ok = np.isfinite(z)
    if ok.sum() < 2:
        return track.axis[:, 2].copy()
    z = np.interp(np.arange(len(z)), np.flatnonzero(ok), z[ok])
    return median_filter(z, TOP_SMOOTH, mode="nearest")


def switch_zone(frame: TrackFrame, rail_xyz: np.ndarray) -> np.ndarray:
    """(M,) the stations in switches and crossings: ``SWITCH_POINTS`` or more rail points lie
    within ``SWITCH_INNER_M`` of the centre and a metre along (another rail between the
    track's own), padded by ``SWITCH_PAD_M``. There the track centre the tracker gives may
    follow either branch, and the wires of both tracks hang over it."""
    tree = cKDTree(frame.a[:, :2])
    d, k = tree.query(rail_xyz[:, :2], distance_upper_bound=SWITCH_INNER_M + 1.0)
    ok = np.isfinite(d)
    loc = frame.local(rail_xyz[ok], k[ok])
    inner = (np.abs(loc[:, 1]) <= SWITCH_INNER_M) & (np.abs(loc[:, 0]) <= 1.0)
    hit = np.bincount(k[ok][inner], minlength=len(frame)) >= SWITCH_POINTS
    pad = int(round(SWITCH_PAD_M))
    near = np.convolve(hit.astype(int), np.ones(2 * pad + 1, int), mode="same")
    return near > 0


def find_tracks(rail_xyz: np.ndarray, measure: MeasureConfig) -> list[TrackFrame]:
    """Frames of the tracks that the rail points form (gauge-paired lines), at the top of rail
    of :func:`rail_top`."""
    if len(rail_xyz) < 20:
        return []
    cfg = RailsConfig()
    tracks = detect_tracks(rail_xyz, cfg, candidates=np.arange(len(rail_xyz)))
    out = []
    for t in tracks:
        if len(t.axis) < 2:
            continue
        t.axis = t.axis.copy()
        t.axis[:, 2] = rail_top(t, rail_xyz)
        f = frame_of(t)
        f.switch = switch_zone(f, rail_xyz)
        out.append(f)
    return out


@dataclass
class Assignment:
    """Points given to the track they are nearest to: track, station and (along, left, up)."""

    track: np.ndarray  # (N,) track index, -1 for none
    station: np.ndarray  # (N,) nearest station index on that track
    local: np.ndarray  # (N, 3) along, left, up


def assign(points: np.ndarray, frames: list[TrackFrame], max_lateral: float) -> Assignment:
    """Give each point to the nearest track in plan, if within ``max_lateral`` m of it."""
    n = len(points)
    out = Assignment(np.full(n, -1), np.zeros(n, int), np.full((n, 3), np.nan))
    if not frames or n == 0:
        return out
    owner = np.concatenate([np.full(len(f), i) for i, f in enumerate(frames)])
    index = np.concatenate([np.arange(len(f)) for f in frames])
    tree = cKDTree(np.concatenate([f.a[:, :2] for f in frames]))
    d, j = tree.query(points[:, :2], distance_upper_bound=max_lateral + 2.0)
    ok = np.isfinite(d)
    for i, f in enumerate(frames):
        sel = np.flatnonzero(ok & (owner[np.minimum(j, len(owner) - 1)] == i))
        if len(sel) == 0:
            continue
        k = index[j[sel]]
        loc = f.local(points[sel], k)
        keep = np.abs(loc[:, 1]) <= max_lateral
        sel, k, loc = sel[keep], k[keep], loc[keep]
        out.track[sel], out.station[sel], out.local[sel] = i, k, loc
    return out
