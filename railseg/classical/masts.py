"""Catenary masts and portals: slim vertical columns beside the tracks up to wire height.

A 0.5 m column grid is filled with the points ``min_height`` m above the rail top and
``min_lateral``..``max_lateral`` m beside a track. Connected columns form candidates; a mast is
a candidate with a small footprint whose top reaches the wire height of its track (estimated
from the contact wire points found before, else ``default_contact``) without towering far
above it. All points of a mast's columns above its local ground (a low quantile of a ring
around it) are labelled, and two legs joined by points along the line between them at their
top height form a portal, whose cross beam is labelled too. A candidate needs contact or
catenary wire points of the wire stage nearby (``wire_radius``): poles beside track without an
overhead line (signal and lamp posts on unelectrified lines) are no masts.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field
from scipy import ndimage
from scipy.spatial import cKDTree

from railseg.classes import CATENARY_WIRE, CONTACT_WIRE
from railseg.classical.corridor import Corridor
from railseg.classical.tracks import Track
from railseg.section import Section


class MastConfig(Section):
    cell: float = Field(0.5, gt=0, description="column grid cell (m)")
    min_lateral: float = Field(1.6, description="min mast offset from a track axis (m)")
    max_lateral: float = Field(6.5, description="max mast offset from a track axis (m)")
    # ge 0.3: the masts never take a rail point, so rails are labelled for own points only
    min_height: float = Field(
        0.6, ge=0.3, description="column points start this high above rail (m)"
    )
    max_footprint: float = Field(1.6, gt=0, description="max horizontal extent of a mast (m)")
    shaft_frac: float = Field(0.8, gt=0, description="footprint below this x contact height")
    min_top_frac: float = Field(0.85, gt=0, description="top must reach this x contact height")
    max_top_above: float = Field(3.5, description="top at most this far above the contact (m)")
    min_levels: int = Field(2, ge=1, description="distinct 1 m height levels a column spans")
    default_contact: float = Field(5.5, gt=0, description="contact height when none is found")
    ground_quantile: float = Field(0.5, ge=0, le=1, description="ring quantile = mast foot")
    ground_margin: float = Field(0.3, ge=0, description="labelled from this above the foot (m)")
    beam_below: float = Field(0.7, ge=0, description="portal beam band below the leg top (m)")
    beam_above: float = Field(0.3, ge=0, description="portal beam band above the leg top (m)")
    beam_halfwidth: float = Field(0.5, gt=0, description="portal beam half width (m)")
    min_beam_points: int = Field(4, ge=1, description="points between two legs for a portal")
    wire_radius: float = Field(15.0, gt=0, description="wire points searched around a mast (m)")
    min_wire_points: int = Field(
        5, ge=0, description="contact/catenary points within wire_radius a mast needs (0: off)"
    )


#: Cells of the ring around a mast's columns whose points give its foot level.
PAD = 3


def contact_heights(
    xyz: np.ndarray, corridor: Corridor, labels: np.ndarray, default: float
) -> np.ndarray:
    """Median contact wire height above rail top per track (``default`` where none)."""
    out = np.full(len(corridor.tracks), default)
    idx = np.flatnonzero(labels == CONTACT_WIRE)
    if len(idx) and corridor.tracks:
        f = corridor.frame(xyz[idx])
        for k in range(len(corridor.tracks)):
            if (f.track == k).sum() >= 5:
                out[k] = np.median(f.h[f.track == k])
    return out


def wire_support(
    xyz: np.ndarray, labels: np.ndarray, centre: np.ndarray, mc: MastConfig
) -> np.ndarray:
    """Whether contact or catenary wire runs past each candidate (``centre`` (M, 2) xy).

    A mast carries the overhead line: without ``min_wire_points`` wire points within
    ``wire_radius`` m (horizontally) a pole beside unelectrified track is a signal or lamp post.
    """
    if mc.min_wire_points <= 0 or len(centre) == 0:
        return np.ones(len(centre), bool)
    w = np.flatnonzero((labels == CONTACT_WIRE) | (labels == CATENARY_WIRE))
    if len(w) < mc.min_wire_points:
        return np.zeros(len(centre), bool)
    tree = cKDTree(np.asarray(xyz[w, :2], np.float64))
    n = tree.query_ball_point(centre, mc.wire_radius, return_length=True)
    return np.asarray(n) >= mc.min_wire_points


def _top(p: np.ndarray, track: Track) -> float:
    """Mast top: the highest points unless they run along the track (a feeder on the top)."""
    z = p[:, 2]
    t = track.tangent[len(track.tangent) // 2]
    for _ in range(3):
        hi = z > z.max() - 0.2
        along = p[hi, :2] @ t
        across = p[hi, 0] * t[1] - p[hi, 1] * t[0]
        if np.ptp(along) < 0.7 or np.ptp(across) > 0.5 or hi.all():
            break
        z = np.where(hi, -np.inf, z)
    return float(z.max())


def _beam(
    xyz: np.ndarray,
    cand: np.ndarray,
    foot: np.ndarray,
    toward: np.ndarray,
    top: float,
    cfg: MastConfig,
    reach: float,
) -> np.ndarray:
    """Points of a portal beam leaving a leg at ``foot`` (xy) along ``toward`` at its top.

    The beam is the run of points from the leg (gaps < 2.5 m) along the line; it counts only
    if it reaches past the track axis, ``reach`` m away, with nothing at its height beside it.
    """
    p = xyz[cand, :2] - foot
    u = p @ toward
    off = np.abs(p[:, 0] * toward[1] - p[:, 1] * toward[0])
    z = xyz[cand, 2]
    k = np.flatnonzero(
        (u > 0.3)
        & (u < 45.0)
        & (off < cfg.beam_halfwidth)
        & (z > top - cfg.beam_below)
        & (z < top + cfg.beam_above)
    )
    if len(k) < cfg.min_beam_points:
        return np.zeros(0, np.int64)
    k = k[np.argsort(u[k])]
    gaps = np.flatnonzero(np.diff(np.r_[0.3, u[k]]) > 2.5)
    k = k[: gaps[0]] if len(gaps) else k
    if len(k) < cfg.min_beam_points or u[k[-1]] < reach + 1.0:
        return np.zeros(0, np.int64)
    side = (u > 0.3) & (u < u[k[-1]]) & (off > 2 * cfg.beam_halfwidth)
    side &= (off < 4 * cfg.beam_halfwidth) & (z > top - cfg.beam_below) & (z < top + cfg.beam_above)
    if side.sum() > 0.5 * len(k):  # a roof or deck beside the line, not a slim beam
        return np.zeros(0, np.int64)
    return cand[k]


def segment_masts(
    xyz: np.ndarray, corridor: Corridor, labels_so_far: np.ndarray, mast_cfg: MastConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mast and portal points beside the ``corridor``'s tracks.

    ``xyz`` (N, 3) local; ``labels_so_far`` uint8 (N,) training indices of the earlier stages
    (contact wire points give the wire height). Returns mask (N,) bool, confidence (N,)
    float32 and instance (N,) uint32 (one id per mast, one per portal, 0 elsewhere).
    """
    mc, tracks = mast_cfg, corridor.tracks
    n = len(xyz)
    mask, conf, inst = np.zeros(n, bool), np.zeros(n, np.float32), np.zeros(n, np.uint32)
    if not tracks or n == 0:
        return mask, conf, inst
    hc = contact_heights(xyz, corridor, labels_so_far, mc.default_contact)
    hi = float(hc.max()) + mc.max_top_above + 1.0
    cand = corridor.near(mc.max_lateral, mc.min_height, hi)
    cand = cand[labels_so_far[cand] == 0]
    f = corridor.frame(xyz[cand])
    tid, d, h = f.track, f.d, f.h
    ok = (h >= mc.min_height) & (h <= hi)
    cand, tid, d, h = cand[ok], tid[ok], d[ok], h[ok]
    col = (np.abs(d) >= mc.min_lateral) & (np.abs(d) <= mc.max_lateral)
    if col.sum() == 0:
        return mask, conf, inst
    # column cells on the corridor's lattice; the grid covers the candidates (and the rings
    # of PAD cells around them), not the whole tile
    lo = np.floor(corridor.origin / mc.cell) * mc.cell
    ij = np.floor((xyz[cand[col], :2] - lo) / mc.cell).astype(np.int64)
    ij0 = np.maximum(ij.min(0) - PAD, 0)
    ij -= ij0
    shaft = h[col] < mc.shaft_frac * hc[tid[col]]  # below the cantilevers and portal beams
    occ = np.zeros(tuple(ij.max(0) + 1), bool)
    occ[ij[shaft, 0], ij[shaft, 1]] = True
    comp, ncomp = ndimage.label(occ, structure=np.ones((3, 3)))
    lab = comp[ij[:, 0], ij[:, 1]] - 1
    inc = lab >= 0
    lab, hh, tt = lab[inc], h[col][inc], tid[col][inc]
    if ncomp == 0:
        return mask, conf, inst
    top = np.full(ncomp, -np.inf)
    np.maximum.at(top, lab, hh)
    track_of = np.zeros(ncomp, np.int64)
    track_of[lab[np.argsort(hh)]] = tt[np.argsort(hh)]  # the track beside the column top
    levels = np.zeros((ncomp, int(hi) + 2), bool)
    levels[lab, hh.astype(np.int64)] = True
    slices = ndimage.find_objects(comp)
    foot = np.array([max(sl[0].stop - sl[0].start, sl[1].stop - sl[1].start) for sl in slices])
    hct = hc[track_of]
    good = (foot * mc.cell <= mc.max_footprint) & (levels.sum(1) >= mc.min_levels)
    good &= (top >= mc.min_top_frac * hct) & (top <= hct + mc.max_top_above)
    mid = np.array([[(s.start + s.stop) / 2 for s in sl] for sl in slices])
    centre = lo + mc.cell * (ij0 + mid)
    good &= wire_support(xyz, labels_so_far, centre, mc)
    ids = np.flatnonzero(good)
    if len(ids) == 0:
        return mask, conf, inst
    # every point of the mast columns (one cell of margin) above the local ground
    pad = PAD
    table = np.zeros(occ.shape, np.int64)  # > 0: mast id; < 0: ring of that mast
    for m, c in enumerate(ids):
        sl = tuple(slice(max(s.start - pad, 0), s.stop + pad) for s in slices[c])
        table[sl] = np.where(table[sl] == 0, -(m + 1), table[sl])
    for m, c in enumerate(ids):
        core = ndimage.binary_dilation(comp[slices[c]] == c + 1, iterations=1)
        sub = table[slices[c]]
        sub[core & (sub <= 0)] = m + 1
    # only points this close to an axis can fall in a mast's cells or ring (see Corridor)
    pool = corridor.near(mc.max_lateral + 3.0 + 1.5 * (mc.max_footprint + (pad + 1) * mc.cell))
    ij_all = np.floor((xyz[pool, :2] - lo) / mc.cell).astype(np.int64) - ij0
    inside = (ij_all >= 0).all(1) & (ij_all[:, 0] < occ.shape[0]) & (ij_all[:, 1] < occ.shape[1])
    near = pool[inside]
    v = table[ij_all[inside, 0], ij_all[inside, 1]]
    near, v = near[v != 0], v[v != 0]
    top_abs = np.zeros(len(ids))
    for m in range(len(ids)):
        ring, core = near[v == -(m + 1)], near[v == m + 1]
        zg = np.quantile(xyz[ring, 2], mc.ground_quantile) if len(ring) else xyz[core, 2].min()
        top_abs[m] = _top(xyz[core], tracks[int(track_of[ids[m]])]) if len(core) else zg
        sel = core[(xyz[core, 2] > zg + mc.ground_margin) & (xyz[core, 2] <= top_abs[m] + 0.3)]
        mask[sel] = True
        inst[sel] = m + 1
        conf[sel] = min(1.0, 0.5 + 0.1 * levels[ids[m]].sum())
        if len(sel) == 0:
            continue
        foot = xyz[sel, :2].mean(0)
        ff = corridor.frame(np.r_[foot, 0.0][None])
        tan = ff.tangent[0, :2] / np.linalg.norm(ff.tangent[0, :2])
        toward = -np.sign(ff.d[0]) * np.array([-tan[1], tan[0]])
        beam = _beam(xyz, cand, foot, toward, top_abs[m], mc, abs(float(ff.d[0])))
        beam = beam[~mask[beam]]
        mask[beam], conf[beam], inst[beam] = True, 0.8, m + 1
    return mask, conf, inst
