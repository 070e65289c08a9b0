"""The legs of a portal as one pole: a portal (two legs and the beam across the tracks) is one
mast instance in the truth, but the network's mast points of its legs fall into two instances
(:func:`railseg.scans.labels.group_instances` joins connected cells only) when the beam is not seen
whole. :func:`merge_portals` joins two instances when a thin horizontal beam is seen between
their tops, and labels the beam points as mast; a pair with no beam seen is joined when it
looks like a portal passing over the sensor, its beam above the field of view (OVERHEAD_*).
Rules and numbers were set on development trips (seeds 7700-7719: 56 portal pairs against 2
pairs of separate masts joined by the overhead rule).

A head-span (two tall masts across the tracks, the wires hung from cross-span wires between
their tops) is one mast instance too; its cross-span wires are too thin to be seen as a beam.
Its legs stand 10-14 m above the rails, where a side mast carrying a cantilever stands 7-10 m
(synthetic/README.md, from common practice): a pair across the track (as OVERHEAD_ACROSS)
HEADSPAN_SPAN apart whose tops both stand at least HEADSPAN_TOP above their local ground
(:class:`railseg.scans.pole_verify.LocalGround`), within HEADSPAN_DTOP of each other, is
joined. On development trips 7700-7719 and 9300-9309 (randomised) no pair of separate masts
across the track reached 9.7 m (of 839), and 6 of the 19 pairs of head-span legs the network
gave as two instances were joined (the others have a leg above the field of view or seen in
part).
"""

from __future__ import annotations

from functools import cache

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from railseg.classes import MAST, OTHER
from railseg.scans.pole_verify import MIN_POINTS, LocalGround, instance_groups, trunk_axis

PORTAL_SPAN = (4.0, 25.0)  # m between the two legs' axes
PORTAL_GAP = 3.0  # m: at most this much of the beam unseen between the legs' top arms, or ...
PORTAL_COVER = 0.5  # ... at least this share of the gap's 0.5 m steps holds beam points
PORTAL_DTOP = 1.0  # m, most difference of the two legs' tops
BEAM_HALF_WIDTH = 0.5  # m
#: a pair with no beam seen is a portal passing over the sensor when it stands across the track
#: (the sensor's x is along it: |cos| of the pair's direction to x below OVERHEAD_ACROSS), within
#: OVERHEAD_AHEAD m ahead or behind, and neither leg reaches OVERHEAD_REACH m towards the other
#: (a mast of its own carries a cantilever towards its track; a portal leg carries none)
OVERHEAD_ACROSS = 0.3
OVERHEAD_AHEAD = 12.0  # m
OVERHEAD_REACH = 0.6  # m
HEADSPAN_SPAN = (8.0, 16.0)  # m between the legs' axes
HEADSPAN_TOP = 10.0  # m, each leg's top above its local ground at least
HEADSPAN_DTOP = 2.5  # m, most difference of the two legs' heights


def _beam(xyz: np.ndarray, a: tuple, b: tuple) -> tuple[np.ndarray | None, bool]:
    """(indices of the beam points between legs ``a`` and ``b``, ((axis, top, points) each) if
    a beam is seen, else None; whether the two are a portal passing over the sensor)."""
    (pa, za, ma), (pb, zb, mb) = a, b
    u = pb - pa
    span = float(np.hypot(*u))
    if not PORTAL_SPAN[0] <= span <= PORTAL_SPAN[1]:
        return None, False
    u = u / span
    ea = float(((xyz[ma, :2] - pa) @ u).max())  # how far each leg's points reach across
    eb = float(span - ((xyz[mb, :2] - pa) @ u).min())
    overhead = (
        abs(u[0]) < OVERHEAD_ACROSS
        and abs(pa[0] + pb[0]) / 2 < OVERHEAD_AHEAD
        and max(ea, eb) < OVERHEAD_REACH
    )
    if abs(za - zb) > PORTAL_DTOP:
        return None, overhead
    gap = span - ea - eb
    rel = xyz[:, :2] - pa
    t, off = rel @ u, np.abs(rel @ np.array([-u[1], u[0]]))
    band = (xyz[:, 2] > min(za, zb) - 1.0) & (xyz[:, 2] < max(za, zb) + 0.5)
    beam = np.flatnonzero((off < BEAM_HALF_WIDTH) & (t > ea) & (t < span - eb) & band)
    cover = len(np.unique(np.floor(t[beam] / 0.5))) / max(gap / 0.5, 1.0)
    return (beam if gap <= PORTAL_GAP or cover >= PORTAL_COVER else None), overhead


def _across(pa: np.ndarray, pb: np.ndarray) -> bool:
    """Do legs at ``pa`` and ``pb`` stand across the track at a head-span's span?"""
    u = pb - pa
    span = float(np.hypot(*u))
    return HEADSPAN_SPAN[0] <= span <= HEADSPAN_SPAN[1] and abs(u[0]) / span < OVERHEAD_ACROSS


def _tall_pair(ha: float, hb: float) -> bool:
    """Are legs of these heights above their ground a head-span's?"""
    return min(ha, hb) >= HEADSPAN_TOP and abs(ha - hb) <= HEADSPAN_DTOP


def merge_portals(
    xyz: np.ndarray, idx: np.ndarray, inst: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Labels and ids with the legs of each portal joined (the lower id) and the beam points
    between them (network class other) labelled mast with that id (module docstring)."""
    ids, members = instance_groups(inst, MIN_POINTS)
    if len(ids) < 2:
        return idx, inst
    legs = [(trunk_axis(xyz[m]), float(xyz[m, 2].max()), m) for m in members]
    ground = LocalGround(xyz)

    @cache
    def height(k: int) -> float:  # asked for only where a pair stands across the track
        axis, top, m = legs[k]
        return top - ground(axis, xyz[m])

    pairs, beams = [], []
    for i in range(len(ids)):
        for j in range(i + 1, len(ids)):
            beam, overhead = _beam(xyz, legs[i], legs[j])
            if beam is not None:
                beams.append((i, beam))
            span = _across(legs[i][0], legs[j][0]) and _tall_pair(height(i), height(j))
            if beam is not None or overhead or span:
                pairs.append((i, j))
    if not pairs:
        return idx, inst
    i, j = np.array(pairs).T
    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(len(ids), len(ids)))
    _, comp = connected_components(graph, directed=False)
    first = np.full(comp.max() + 1, len(ids))
    np.minimum.at(first, comp, np.arange(len(ids)))
    root = ids[first[comp]]  # each joined group takes its lowest id
    idx, inst = idx.copy(), inst.copy()
    for k, mem in enumerate(members):
        inst[mem] = root[k]
    for k, beam in beams:
        free = beam[(idx[beam] == OTHER) & (inst[beam] == 0)]
        idx[free], inst[free] = MAST, root[k]
    return idx, inst
