"""How wide a pole instance can be, as the sensor saw it: thin posts and buildings are no masts.

A catenary mast is at least 0.16 m wide whichever way it is seen: rolled H-beams of HEB 160 to
340 (flanges 0.16-0.30 m), spun concrete columns of 0.26-0.45 m, lattice masts of 0.25-0.70 m
(``synthetic/mast_shapes.py`` gives the sources). Lamp, sign and canopy posts are 0.06-0.16 m.
The network's mast probability does not tell them apart on a sensor or in a place it has not
seen (thin posts on a platform, under the wires, were its most common false poles on another
generator's scans).

A scan measures an object's width across the line of sight well: each point's azimuth about
the sensor is exact to the beam's angle, where its range carries the noise. So for each
instance, :func:`visible_width` takes the points of its trunk (the lower 60 % of its
height: no cantilever or head), their tangential offsets ``range x (azimuth - median)``, and
estimates the width by their 5-95 % extent plus one azimuth step (the median gap between its
distinct azimuths): an object's edges lie up to a step beyond its outermost hits, half a step
on average at each side, so a mast seen by few rays is not taken for a thin post (a column
of width w seen with steps of g gives w - g to w + g). An instance seen in one azimuth column
only has no estimate (infinite): it is not judged.

:data:`MIN_VISIBLE_WIDTH_M` (0.20 m; ``scans.min_visible_width_m``) was chosen on development
sets only (``bench/results/pole_width.md``): of 0.18, 0.20, ..., 0.26 m, the largest that cost
no development set more than one pole (at 0.22 m the rosette unit lost two of its 70 poles).
It is an estimate, not a bound: a mast of HEB 160 (0.16 m) far off, where the rays are 0.08 m
apart or more, can fall below it; the development sets (H-beams of HEB 160-340 among them)
lost at most one pole each.

The other bound is on the far side: an instance whose points reach farther than
:data:`MAX_REACH_M` (20 m; ``scans.max_reach_m``) from its trunk is a building, a canopy or a
bridge, not a pole. The widest masts are portals and head-spans across the tracks; on every
development set no mast instance reached 12 m (its legs and beam; their portal merge comes
later), so 20 m keeps a portal across about eight tracks. On another generator's scans the
network called station structures of 25-50 m masts: 6 of them held 26,000 of its 39,000 false
mast points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: instances whose visible width is estimated below this are no catenary mast (0: off)
MIN_VISIBLE_WIDTH_M = 0.20
#: ... nor those whose points reach farther than this (m) from their trunk (inf: off)
MAX_REACH_M = 20.0
TRUNK_SHARE = 0.6  # the lower share of an instance's height that is its trunk
AZIMUTH_DECIMALS = 5  # radians; azimuths equal to this are one column


def visible_width(xyz: np.ndarray, members: list[np.ndarray]) -> np.ndarray:
    """(K,) float64: an estimate (m) of the width across the line of sight of each
    instance's trunk (module docstring), its points ``members[k]`` of ``xyz`` (sensor frame);
    inf where all its trunk points share one azimuth."""
    out = np.full(len(members), np.inf)
    for k, mem in enumerate(members):
        p = xyz[mem]
        z = p[:, 2]
        trunk = p[z <= z.min() + TRUNK_SHARE * (z.max() - z.min())]
        xy = trunk[:, 0] + 1j * trunk[:, 1]
        mid = xy.mean()
        # azimuths about the instance's own direction: no wrap at +-pi behind the sensor
        az = np.angle(xy * np.conj(mid / abs(mid))) if abs(mid) > 0 else np.angle(xy)
        columns = np.unique(np.round(az, AZIMUTH_DECIMALS))
        if len(columns) < 2:
            continue
        rng = float(np.median(np.abs(xy)))
        lo, hi = rng * np.quantile(az - np.median(az), [0.05, 0.95])
        out[k] = hi - lo + rng * float(np.median(np.diff(columns)))
    return out


@dataclass(frozen=True)
class WidthBounds:
    """How wide a pole instance may be: seen at least ``least_m`` across the line of sight
    (:func:`too_thin`; 0: not judged) and reaching at most ``reach_m`` from its trunk (the
    90th percentile of its points' horizontal distances from it; inf: not judged)."""

    least_m: float = MIN_VISIBLE_WIDTH_M
    reach_m: float = MAX_REACH_M

    def outside(self, xyz: np.ndarray, members: list[np.ndarray], reach: np.ndarray) -> np.ndarray:
        """(K,) bool: the instances (points ``members[k]``, reach ``reach[k]``) outside."""
        return too_thin(xyz, members, self.least_m) | (np.asarray(reach) > self.reach_m)


def too_thin(xyz: np.ndarray, members: list[np.ndarray], least: float) -> np.ndarray:
    """(K,) bool: instances whose visible width is estimated below ``least`` m (none at 0)."""
    if least <= 0:
        return np.zeros(len(members), bool)
    return visible_width(xyz, members) < least
