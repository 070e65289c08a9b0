"""Ray patterns that are not a level beams x columns grid: the non-repetitive rosette, and the
groups of rows whose rays share a heading per column (:func:`row_groups`, for a pitched unit).

A Livox-like unit steers its lasers with two wedge prisms turning at different, incommensurate
rates (Risley prisms): each prism deflects the beam by a quarter of the field of view, so the
sum sweeps a rosette of petals through the centre that fills the circular field of view more
with every scan and never repeats. Scan ``k`` draws the pattern over the times
``(k + j / columns) / rate`` of its columns ``j``: it differs from scan to scan, and the unit's
prism phases come from ``beam_seed``, so the same seed and scan index give the same rays.

Channels are the unit's lasers (:data:`ROSETTE_LASERS`; their prisms' phases spread evenly
over a turn), each firing once or more per column: channel ``c`` is laser ``c % lasers``,
pulse ``c // lasers`` of the column, fired that share of a column later. The rays are laid
out like a grid's (channels x columns, row-major), so each column's time is the grid's.
"""

from __future__ import annotations

import numpy as np

from synthetic.sensor_mount import to_train

#: Lasers of the unit (Livox Avia: six).
ROSETTE_LASERS = 6
#: Prism rates (turns per second): the fast prism and the slow one turning the other way at
#: the golden ratio of its rate (incommensurate: the pattern never repeats).
ROSETTE_HZ = (127.0, -127.0 * 0.6180339887498949)


def rosette_directions(cfg, index: int) -> np.ndarray:
    """Unit ray directions (channels * columns, 3) of scan ``index`` in the sensor frame
    (x ahead, y left, z up), row-major: channel by channel, columns in time order."""
    n, m = cfg.columns, cfg.channels
    c = np.arange(m)
    laser, pulse = c % ROSETTE_LASERS, c // ROSETTE_LASERS
    pulses = -(-m // ROSETTE_LASERS)
    j = np.arange(n)
    t = (index + (j[None, :] + pulse[:, None] / pulses) / n) / cfg.rate_hz  # (m, n) seconds
    phase = np.random.default_rng([cfg.beam_seed, 91]).uniform(0.0, 2 * np.pi, 2)
    a1 = 2 * np.pi * ROSETTE_HZ[0] * t + phase[0] + 2 * np.pi * laser[:, None] / ROSETTE_LASERS
    a2 = 2 * np.pi * ROSETTE_HZ[1] * t + phase[1]
    quarter = np.radians(cfg.hfov_deg) / 4  # each prism's deflection
    u = quarter * (np.cos(a1) + np.cos(a2))  # towards +y (left)
    v = quarter * (np.sin(a1) + np.sin(a2))  # towards +z (up)
    off = np.hypot(u, v)  # angle off the optical axis, at most hfov / 2
    psi = np.arctan2(v, u)
    d = np.stack([np.cos(off), np.sin(off) * np.cos(psi), np.sin(off) * np.sin(psi)], -1)
    return d.reshape(-1, 3)


#: Most a ray's heading may differ from its column's first ray's in one group (rad).
HEADING_TOL = 0.02


def row_groups(dirs: np.ndarray, n_columns: int, pitch_deg: float) -> list[tuple[int, int]]:
    """Row ranges ``[r0, r1)`` of the ray grid within which every ray's heading in the train
    frame lies within :data:`HEADING_TOL` of row ``r0``'s in the same column."""
    rows = len(dirs) // max(n_columns, 1)
    if rows <= 1:
        return [(0, rows)]
    d = to_train(dirs, pitch_deg).reshape(rows, n_columns, 3)
    head = np.arctan2(d[..., 1], d[..., 0])
    groups, start = [], 0
    for r in range(1, rows):
        dev = np.abs((head[r] - head[start] + np.pi) % (2 * np.pi) - np.pi).max()
        if dev > HEADING_TOL:
            groups.append((start, r))
            start = r
    return [*groups, (start, rows)]
