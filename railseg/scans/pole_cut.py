"""Pole instances whose top the scan's field of view cuts off: the verifier cannot judge them.

The pole verifier (:mod:`railseg.scans.pole_verify`) tells a catenary mast from a post by what
it carries: predicted wires within a few metres of its axis, its top above them, its height.
A sensor sees a near mast only up to the top of its vertical field: at 7 m, a unit looking up
15 degrees (a 16-beam spinning unit, seed 001's forward 120-degree unit) sees 1.9 m above
itself, so the mast shows as a stub of 2-4 m with no wire near it, and the verifier rejects it.
On the development families of ``bench.generalization --scans`` these were the most common
missed masts: of the 16-beam unit's 66, 52 were labelled mast by the network and given back
after it, 29 of them within 12 m. The verifier was fitted on a unit whose field reaches 22.5
degrees up, where this happens within a few metres only.

An instance is *cut off* when its highest point lies within :data:`CUT_DEG` of the highest
elevation of the whole scan (the sensor's top beam: points are in the sensor's own frame, so
the edge does not depend on the mount's pitch). Such an instance within :data:`MAX_RANGE_M` is
kept on the network's word alone, when its points' mean mast probability is at least
:data:`MIN_MAST_PROB`; the width bounds (:mod:`railseg.scans.pole_width`) still apply.
The three numbers were set on development sets only (``bench/results/pole_cut.md``).
"""

from __future__ import annotations

import numpy as np

#: degrees: a top this close to the scan's highest elevation is cut off by the field of view
CUT_DEG = 1.0
#: m: cut-off instances farther than this are judged by the verifier as before
MAX_RANGE_M = 15.0
#: the mean network mast probability a cut-off instance needs to be kept without the verifier
MIN_MAST_PROB = 0.8


def cut_off(xyz: np.ndarray, members: list[np.ndarray], deg: float = CUT_DEG) -> np.ndarray:
    """(K,) bool: the instances (points ``members[k]`` of ``xyz``, sensor frame) whose highest
    point lies within ``deg`` degrees of the scan's highest elevation."""
    if not len(members):
        return np.zeros(0, bool)
    elevation = np.degrees(np.arctan2(xyz[:, 2], np.hypot(xyz[:, 0], xyz[:, 1])))
    edge = float(elevation.max()) - deg
    return np.array([float(elevation[m].max()) >= edge for m in members])


def trusted(
    xyz: np.ndarray, members: list[np.ndarray], mast_prob: np.ndarray, range_m: np.ndarray
) -> np.ndarray:
    """(K,) bool: cut-off instances near enough and sure enough to keep without the verifier
    (``mast_prob`` and ``range_m``: the verifier's features of the same instances)."""
    near = (np.asarray(range_m) <= MAX_RANGE_M) & (np.asarray(mast_prob) >= MIN_MAST_PROB)
    return near & cut_off(xyz, members)
