"""GNSS fixes against the rail map, before a replay or a ground truth uses them: fixes outside
the map's extent blame the GNSS file (swapped latitude and longitude, another frame); a first
fix far from every rail blames the map."""

from __future__ import annotations

import numpy as np

from railseg.errors import InputError
from railseg.localization.railmap import RailMap, RailMapConfig

FIRST = 10  # fixes of which one at least must lie within the map


def check_fixes(rmap: RailMap, xy: np.ndarray, source: str) -> None:
    """:func:`check_fixes_inside` for the first fixes, then :func:`check_near` for the first."""
    check_fixes_inside(rmap, xy, source)
    check_near(rmap, np.asarray(xy, np.float64).reshape(-1, 2)[0])


def check_near(rmap: RailMap, xy: np.ndarray) -> None:
    """InputError naming the map when a point (2,) or any of (K, 2) is farther than
    ``near_m`` from every rail."""
    cfg: RailMapConfig = rmap.cfg
    max_dist = cfg.near_m
    pts = np.asarray(xy, np.float64).reshape(-1, 2)
    _, _, d, _ = rmap.nearest(pts)
    bad = np.flatnonzero(~(d <= max_dist))
    if len(bad):
        x, y = pts[bad[0]]
        raise InputError(
            rmap.source,
            f"no rail within {max_dist:g} m of ({x:.1f}, {y:.1f}) (nearest {d[bad[0]]:.1f} m away)",
        )


def check_fixes_inside(rmap: RailMap, xy: np.ndarray, source: str) -> None:
    """InputError naming the GNSS file ``source`` when none of the first :data:`FIRST` fixes
    (K, 2) lies within the map's extent (plus ``near_m``): the fixes, not the map, are wrong
    (swapped latitude and longitude, or another frame)."""
    pts = np.asarray(xy, np.float64).reshape(-1, 2)[:FIRST]
    cfg: RailMapConfig = rmap.cfg
    near = cfg.near_m
    lo, hi = rmap.extent[0] - near, rmap.extent[1] + near
    inside = ((pts >= lo) & (pts <= hi)).all(axis=1)
    if len(pts) and not inside.any():
        x, y = pts[0]
        raise InputError(
            source,
            f"the GNSS fixes lie outside the map: the first at ({x:.1f}, {y:.1f}) local, "
            f"the rails span ({lo[0] + near:.1f}..{hi[0] - near:.1f}, "
            f"{lo[1] + near:.1f}..{hi[1] - near:.1f}) "
            "(latitude and longitude swapped?)",
        )
