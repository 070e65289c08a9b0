"""Objects inside the clearance envelope: points within ``clearance.envelope_m`` of a wire.

The wires are the measured contact wires and messengers (every metre, densified to
``STEP_M``). Looked at are the points that are neither railway nor ground (nor noise, nor the power
system's other wires: :data:`NOT_OBJECTS`). Left out are the
overhead line's own hardware and the trains under it: points within ``support_zone_m`` along
the track of a support (cantilevers, registration arms), points between a track's contact wire
and its messenger (droppers), and points below the contact wire within
``vehicle_gauge_half_width_m`` of the track centre that are not classified vegetation (a
train's roof; a tree there is still reported). The rest is grouped into objects (touching
``CELL_M`` cells in plan); an object of ``min_points`` points or more is inside the envelope,
and its closest point gives its distance. Lone points (noise, birds) are no objects, nor is a
wire the classification left unlabelled (a crossover's contact wire, a feeder: points along a
line, :func:`_wire_like`). An object
classified bridge deck, or one above the contact wire that reaches across its track (points
``ACROSS_M`` or more on both sides of the centre line), is a structure over the line (a
bridge, a tunnel, a canopy): the line is built to pass under it, so it is an exceedance only
within the electrical clearance ``min_distance_m``; any other object (a tree, a post) is one
anywhere in the envelope.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from railseg.features import cell_groups, near_anchors
from railseg.ohl.config import ClearanceLimits
from railseg.ohl.frames import TrackFrame, assign
from railseg.ohl.wires import WireProfile

#: spacing the wire polylines are densified to before distances are taken (m)
STEP_M = 0.2
#: plan cell edge of the object grouping (m)
CELL_M = 0.5
#: ASPRS codes of vegetation (low, medium, high)
VEGETATION = (3, 4, 5)
#: droppers lie within this of the wire plane, laterally (m)
DROPPER_HALF_WIDTH_M = 0.3
#: a structure over the line reaches this far (m) to either side of the track centre, among
#: its points within ``REACH_M`` in plan
ACROSS_M, REACH_M = 1.0, 5.0
#: ASPRS codes that are no objects in the envelope: noise (7, 18), other wires of the power
#: system (13 guard wire, 16 insulator)
NOT_OBJECTS = (7, 13, 16, 18)
#: an object whose points' second spread is under this share of their first, along this
#: length (m, four of its spreads) or more, is a wire: one the classification missed
WIRE_SPREAD, WIRE_LENGTH_M = 0.1, 3.0
#: ASPRS bridge deck: a structure over the line
BRIDGE = (17,)


@dataclass
class EnvelopeObject:
    xyz: np.ndarray  # (3,) its point closest to a wire
    distance: float  # m from the nearest wire
    points: int
    track: int
    station: float
    vegetation: bool
    over_line: bool = False  # a structure across the track above the wire


def wire_points(frame: TrackFrame, wire: WireProfile) -> np.ndarray:
    """(K, 3) local points of the wire where measured, densified to ``STEP_M``."""
    p = frame.a + wire.stagger[:, None] * frame.c + wire.height[:, None] * frame.u
    ok = wire.found
    out = []
    for k in np.flatnonzero(ok[:-1] & ok[1:]):
        t = np.arange(0.0, 1.0, STEP_M)[:, None]
        out.append(p[k] + t * (p[k + 1] - p[k]))
    return np.concatenate(out) if out else np.zeros((0, 3))


def _excluded(
    frames: list[TrackFrame],
    contact: list[WireProfile],
    messenger: list[WireProfile],
    support_stations: list[np.ndarray],
    pts: np.ndarray,
    vegetation: np.ndarray,
    cfg: ClearanceLimits,
) -> tuple[np.ndarray, ...]:
    got = assign(pts, frames, 8.0)
    drop = np.zeros(len(pts), bool)
    station = np.full(len(pts), np.nan)
    for i, f in enumerate(frames):
        sel = np.flatnonzero(got.track == i)
        k = got.station[sel]
        along, left, up = got.local[sel].T
        s = f.s[k] + along
        station[sel] = s
        sup = support_stations[i]
        if len(sup):
            j = np.clip(np.searchsorted(sup, s), 1, len(sup)) - 1
            gap = np.minimum(np.abs(s - sup[j]), np.abs(s - sup[np.minimum(j + 1, len(sup) - 1)]))
            drop[sel] |= gap <= cfg.support_zone_m
        hc, sc, hm = contact[i].height[k], contact[i].stagger[k], messenger[i].height[k]
        between = np.abs(left - sc) <= DROPPER_HALF_WIDTH_M
        between &= (up >= hc - 0.1) & (up <= np.where(np.isfinite(hm), hm, hc) + 0.3)
        drop[sel] |= between
        gauge = (np.abs(left) <= cfg.vehicle_gauge_half_width_m) & (up < hc - 0.3)
        drop[sel] |= gauge & ~vegetation[sel]
    return drop, got.track, station, got.local[:, 1], got.local[:, 2] - _contact_at(got, contact)


def _contact_at(got: object, contact: list[WireProfile]) -> np.ndarray:
    """The contact wire's height at each point's station, interpolated between the metres
    where it was measured (under a bridge the aircraft does not see it); NaN off the tracks
    and on a track where it was measured nowhere."""
    out = np.full(len(got.track), np.nan)
    for i, w in enumerate(contact):
        sel = got.track == i
        ok = np.flatnonzero(w.found)
        if len(ok):
            out[sel] = np.interp(got.station[sel], ok, w.height[ok])
    return out


def _wire_like(p: np.ndarray) -> bool:
    """Whether the points form a wire left unclassified: a line (the second spread under
    ``WIRE_SPREAD`` of the first) at least ``WIRE_LENGTH_M`` long, such as a crossover's
    contact wire over the track or a feeder. No tree, post or roof is one."""
    if len(p) < 3:
        return False
    ev = np.linalg.eigvalsh(np.cov((p - p.mean(axis=0)).T))
    return bool(
        ev[2] > 0 and ev[1] <= WIRE_SPREAD**2 * ev[2] and 4 * np.sqrt(ev[2]) >= WIRE_LENGTH_M
    )


def _across(others: np.ndarray, tree: cKDTree, p: np.ndarray, frames: list[TrackFrame]) -> bool:
    """Whether the structure at ``p`` reaches ``ACROSS_M`` to both sides of its track: the
    points within ``REACH_M`` of it in plan and no more than a metre below it."""
    near = np.asarray(tree.query_ball_point(p[:2], REACH_M), dtype=np.int64)
    near = near[others[near, 2] >= p[2] - 1.0]
    got = assign(others[near], frames, REACH_M + 1.0)
    left = got.local[got.track >= 0, 1]
    return bool(len(left) and left.min() <= -ACROSS_M and left.max() >= ACROSS_M)


def envelope_objects(
    frames: list[TrackFrame],
    contact: list[WireProfile],
    messenger: list[WireProfile],
    support_stations: list[np.ndarray],
    others: np.ndarray,
    others_code: np.ndarray,
    cfg: ClearanceLimits,
) -> list[EnvelopeObject]:
    """Every object inside the envelope (module docstring), nearest first."""
    wires = [wire_points(f, w) for i, f in enumerate(frames) for w in (contact[i], messenger[i])]
    wires = np.concatenate([w for w in wires if len(w)] or [np.zeros((0, 3))])
    if len(wires) == 0 or len(others) == 0:
        return []
    pool = near_anchors(others, wires, cfg.envelope_m)  # the rest lies too far to matter
    others, others_code = others[pool], others_code[pool]
    d, _ = cKDTree(wires).query(others, distance_upper_bound=cfg.envelope_m)
    cand = np.flatnonzero(np.isfinite(d))
    if len(cand) == 0:
        return []
    cand = cand[~np.isin(others_code[cand], NOT_OBJECTS)]
    veg = np.isin(others_code[cand], VEGETATION)
    drop, track, station, left, above = _excluded(
        frames, contact, messenger, support_stations, others[cand], veg, cfg
    )
    keep = ~drop
    cand, veg, track, station = cand[keep], veg[keep], track[keep], station[keep]
    left, above = left[keep], above[keep]
    if len(cand) == 0:
        return []
    tree = None  # of the pool, made when an object needs it
    out = []
    for idx in cell_groups(others[cand], CELL_M):
        if len(idx) < cfg.min_points or _wire_like(others[cand[idx]]):
            continue
        best = idx[np.argmin(d[cand[idx]])]
        over = bool(np.isin(others_code[cand[idx]], BRIDGE).mean() >= 0.5)
        high = above[idx][np.isfinite(above[idx])]
        if not over and len(high) and np.median(high) > 0:
            tree = tree if tree is not None else cKDTree(others[:, :2])
            over = _across(others, tree, others[cand[best]], frames)
        out.append(
            EnvelopeObject(
                others[cand[best]].copy(),
                float(d[cand[best]]),
                len(idx),
                int(track[best]),
                float(station[best]),
                bool(veg[idx].mean() >= 0.5),
                over,
            )
        )
    return sorted(out, key=lambda o: o.distance)
