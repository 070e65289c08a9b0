"""Contact and catenary (messenger) wires above detected tracks.

Only points in the corridor prefilter (:meth:`~railseg.classical.corridor.Corridor.near`) are
looked at. Each candidate gets (s, d, h) coordinates of its nearest track axis; the
contact band is the height (above rail top) whose histogram bin is covered all along the track,
so no national height is assumed. The contact wire is then found by
:func:`~railseg.classical.contact.detect_contact` and the messenger by region growing above it
(:func:`~railseg.classical.catenary.grow_catenary`, seed 000 section 8.3).
"""

from __future__ import annotations

import numpy as np

from railseg.classical.catenary import CatenaryConfig, grow_catenary
from railseg.classical.contact import ContactConfig, detect_contact
from railseg.classical.corridor import Corridor


def contact_band(s: np.ndarray, d: np.ndarray, h: np.ndarray, cfg: ContactConfig) -> float | None:
    """Contact wire height above rail top, estimated from the data; None if no wire.

    Each height bin is scored by how many along-track cells it covers (a wire covers them all,
    a bridge deck or a tree only a few); the lowest bin within 70 % of the best score wins, as
    the messenger lies above the contact wire.
    """
    k = (np.abs(d) < cfg.max_lateral) & (h >= cfg.min_height) & (h <= cfg.max_height)
    if k.sum() < cfg.min_points:
        return None
    hb = ((h[k] - cfg.min_height) / cfg.bin).astype(np.int64)
    sb = ((s[k] - s[k].min()) / cfg.s_cell).astype(np.int64)
    nb = int((cfg.max_height - cfg.min_height) / cfg.bin) + 1
    w = max(int(round(cfg.band_tol / cfg.bin)) - 1, 0)  # smoothing half width in bins
    occ = np.zeros((nb + 2 * w, sb.max() + 1), bool)
    for o in range(-w, w + 1):
        occ[hb + w + o, sb] = True
    score = occ.sum(1)[w : w + nb] if w else occ.sum(1)
    best = score.max()
    if best < cfg.min_coverage:
        return None
    b = int(np.flatnonzero(score >= 0.7 * best)[0])
    while b + 1 < nb and score[b + 1] >= score[b] and score[b] < best:
        b += 1  # climb to the first peak
    e = b
    while e + 1 < nb and score[e + 1] == score[b]:
        e += 1  # end of its plateau
    h0 = cfg.min_height + (0.5 * (b + e) + 0.5) * cfg.bin
    sel = k.nonzero()[0][np.abs(h[k] - h0) <= cfg.band_tol]
    return float(np.median(h[sel]))


def segment_wires(
    xyz: np.ndarray, corridor: Corridor, contact_cfg: ContactConfig, catenary_cfg: CatenaryConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contact and catenary wires of each track of the ``corridor``.

    ``xyz`` (N, 3) local coordinates (the points the corridor was built on); heights are taken
    above the nearest track axis (rail top). Returns the contact mask, the catenary mask (bool
    (N,)) and a float32 (N,) confidence (0 outside both masks).
    """
    cc, kc = contact_cfg, catenary_cfg
    n = len(xyz)
    contact, catenary = np.zeros(n, bool), np.zeros(n, bool)
    conf = np.zeros(n, np.float32)
    reach = cc.max_lateral + kc.cross_reach
    cand = corridor.near(reach, cc.min_height, cc.max_height + kc.max_above)
    if not corridor.tracks or len(cand) == 0:
        return contact, catenary, conf
    f = corridor.frame(xyz[cand])
    for k in range(len(corridor.tracks)):
        mine = np.flatnonzero((f.track == k) & (np.abs(f.d) < reach))
        if len(mine) < cc.min_points:
            continue
        sk, dk, hk = f.s[mine], f.d[mine], f.h[mine]
        hc = contact_band(sk, dk, hk, cc)
        if hc is None:
            continue
        ci, c_conf, wire_d = detect_contact(sk, dk, hk, hc, cc)
        contact[cand[mine[ci]]] = True
        conf[cand[mine[ci]]] = c_conf
        mi, m_conf = grow_catenary(sk, dk, hk, hc, wire_d, kc)
        catenary[cand[mine[mi]]] = True
        conf[cand[mine[mi]]] = m_conf
    catenary &= ~contact
    return contact, catenary, conf
