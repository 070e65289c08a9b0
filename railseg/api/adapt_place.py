"""Where each scan of a trip was taken, for ``railseg adapt-scans``' teacher (no truth poses).

- :func:`gnss_poses`: the position interpolated at the scan's time between the GNSS fixes
  (``gnss.csv``; outages bridged), the heading the map's rail direction at the nearest rail
  point, turned to the direction of travel of the fixes (over ``window_s`` either side; at a
  standstill, the last one). The sensor frame is x forward, y left.
- :func:`replay_poses`: the streaming :class:`~railseg.localization.localizer.Localizer`
  (odometry, pole landmarks of a given scan model, the rail-map filter, every fix as it falls
  due, as ``railseg replay --gnss all`` runs it); the scans before its start keep their GNSS
  pose.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railseg.localization.railmap import RailMap
from railseg.localization.trip_io import Trip


def gnss_poses(trip: Trip, rmap: RailMap, window_s: float = 2.0) -> np.ndarray:
    """(S, 3) x, y, heading of every scan from the GNSS fixes and the map (module docstring)."""
    g, t = trip.gnss, trip.times
    x, y = np.interp(t, g.t, g.xy[:, 0]), np.interp(t, g.t, g.xy[:, 1])
    _, _, _, heading = rmap.nearest(np.column_stack([x, y]))
    ahead = np.interp(t + window_s, g.t, g.xy[:, 0]), np.interp(t + window_s, g.t, g.xy[:, 1])
    back = np.interp(t - window_s, g.t, g.xy[:, 0]), np.interp(t - window_s, g.t, g.xy[:, 1])
    dx, dy = ahead[0] - back[0], ahead[1] - back[1]
    moving = np.hypot(dx, dy) > 1.0
    forward = np.cos(heading) * dx + np.sin(heading) * dy >= 0
    sign = np.ones(len(t))
    last = 1.0
    for k in range(len(t)):  # at a standstill, the last direction of travel
        if moving[k]:
            last = 1.0 if forward[k] else -1.0
        sign[k] = last
    first = np.flatnonzero(moving)
    if len(first):  # before the first motion: the first direction of travel
        sign[: first[0]] = 1.0 if forward[first[0]] else -1.0
    heading = np.where(sign < 0, heading + np.pi, heading)
    return np.column_stack([x, y, (heading + np.pi) % (2 * np.pi) - np.pi])


def replay_poses(
    trip: Trip, model: Path, fallback: np.ndarray, seed: int = 0, threads: int = 1
) -> tuple[np.ndarray, int]:
    """(S, 3) poses from the streaming localizer with ``model``'s pole landmarks (module
    docstring), and how many scans it placed."""
    from railseg.config import Settings
    from railseg.localization.localizer import Localizer
    from railseg.localization.replay_inputs import GnssUse, fed_rows

    settings = Settings()
    max_std = settings.localization.measure.gnss_max_std_m
    rows, due = fed_rows(trip, max_std, GnssUse())
    out, placed, done = fallback.copy(), 0, 0
    with Localizer(
        trip.map_path,
        settings,
        frame=trip.frame,
        seed=seed,
        landmarks="net",
        model=model,
        net_threads=threads,
    ) as loc:
        for k in range(len(trip)):
            fixes, done = (rows[done : due[k]] if due[k] > done else None), int(due[k])
            est = loc.step(trip.scan(k), float(trip.times[k]), fixes)
            if est.started and np.isfinite(est.xy).all():
                out[k] = (est.xy[0], est.xy[1], est.heading)
                placed += 1
    return out, placed
