"""A classified single-track corridor with known overhead-line geometry, for the ohl tests.

Straight track along +x at y = 0, top of rail at ``RAIL_Z``; masts every ``SPAN`` m on the
left (y = +3.2); contact wire zig-zag +-``STAGGER`` at the supports, ``HEIGHT`` above the rail;
messenger ``SYSTEM`` above it at the supports with a parabolic sag. Faults on request: the
contact wire lowered by ``LOW`` at one support, one support's stagger ``WIDE``, one mast
leaning ``LEAN_DEG`` across the track, a shrub (vegetation) ``TREE_GAP`` from the wire.
Points carry a little noise; codes are the LAS codes of railseg.classes (ground 2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railseg.ohl.frames import TrackFrame

RAIL_Z, HEIGHT, SYSTEM, STAGGER, SPAN, SAG = 10.0, 5.5, 1.4, 0.3, 50.0, 0.25
LOW, WIDE, LEAN_DEG, TREE_GAP = 0.25, 0.55, 4.0, 0.6
LENGTH = 300.0
HALF_SPAN = (1.435 + 0.072) / 2
SUPPORTS = np.arange(25.0, LENGTH - 10, SPAN)  # 25, 75, ..., 275
LOW_AT, WIDE_AT, LEAN_AT, TREE_AT = 2, 4, 1, 100.0  # support indices; the tree's x


@dataclass
class Corridor:
    xyz: np.ndarray
    code: np.ndarray
    heights: np.ndarray  # true contact height at each support
    staggers: np.ndarray  # true stagger at each support


def _wire(xs: np.ndarray, at: np.ndarray, values: np.ndarray) -> np.ndarray:
    return np.interp(xs, at, values)


def build(faults: bool = False, wires: bool = True, seed: int = 0) -> Corridor:
    """The corridor's points (module docstring)."""
    rng = np.random.default_rng(seed)
    parts: list[tuple[np.ndarray, int]] = []
    n = lambda k, s: rng.normal(0, s, k)  # noqa: E731
    # rails: head points every 5 cm, both rails
    x = np.arange(0, LENGTH, 0.05)
    for side in (1, -1):
        y = side * HALF_SPAN + rng.uniform(-0.03, 0.03, len(x))
        parts.append((np.column_stack([x, y, RAIL_Z + n(len(x), 0.005)]), 10))
    # ground (embankment 1 m below the rail top) on a 0.5 m grid
    gx, gy = np.meshgrid(np.arange(0, LENGTH, 0.5), np.arange(-12, 12, 0.5))
    ground = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, RAIL_Z - 1.0)])
    parts.append((ground[np.abs(ground[:, 1]) > 2.0], 2))
    heights = np.full(len(SUPPORTS), HEIGHT)
    staggers = STAGGER * np.where(np.arange(len(SUPPORTS)) % 2 == 0, 1.0, -1.0)
    if faults:
        heights[LOW_AT] -= LOW
        staggers[WIDE_AT] = WIDE
    for k, sx in enumerate(SUPPORTS):
        lean = np.radians(LEAN_DEG) if faults and k == LEAN_AT else 0.0
        z = np.arange(RAIL_Z - 1.0, RAIL_Z + HEIGHT + SYSTEM + 0.6, 0.05)
        ang = rng.uniform(0, 2 * np.pi, len(z))
        px = sx + 0.15 * np.cos(ang)
        py = 3.2 + 0.15 * np.sin(ang) - np.tan(lean) * (z - (RAIL_Z - 1.0))  # leans to the track
        parts.append((np.column_stack([px, py, z]), 15))
    if wires:
        xs = np.arange(SUPPORTS[0], SUPPORTS[-1], 0.25)
        st = _wire(xs, SUPPORTS, staggers)
        hc = _wire(xs, SUPPORTS, heights)
        parts.append(
            (np.column_stack([xs, st + n(len(xs), 0.01), RAIL_Z + hc + n(len(xs), 0.01)]), 14)
        )
        u = (xs - SUPPORTS[0]) % SPAN / SPAN
        hm = hc + SYSTEM - 4 * SAG * u * (1 - u)
        parts.append(
            (np.column_stack([xs, st + n(len(xs), 0.01), RAIL_Z + hm + n(len(xs), 0.01)]), 64)
        )
    if faults:  # a shrub beside the line, its nearest point TREE_GAP from the wire
        wy = float(_wire(np.array([TREE_AT]), SUPPORTS, staggers)[0])
        c = np.array([TREE_AT, wy - TREE_GAP - 0.8, RAIL_Z + HEIGHT])
        d = rng.normal(size=(300, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        parts.append((c + 0.8 * d, 5))
    xyz = np.concatenate([p for p, _ in parts])
    code = np.concatenate([np.full(len(p), c, np.uint8) for p, c in parts])
    return Corridor(xyz, code, heights, staggers)


def straight_frame(n: int) -> TrackFrame:
    """The frame of a straight track of ``n`` metres along +x at y = 0, z = 0."""
    s = np.arange(n, dtype=float)
    a = np.column_stack([s, np.zeros(n), np.zeros(n)])
    t = np.tile([1.0, 0.0, 0.0], (n, 1))
    c = np.tile([0.0, 1.0, 0.0], (n, 1))
    u = np.tile([0.0, 0.0, 1.0], (n, 1))
    return TrackFrame(s, a, t, c, u, 1.435)
