"""A mast holds a wire: a pole out of its cantilever's reach of every wire is no mast."""

from __future__ import annotations

import numpy as np
from ohl_corridor import straight_frame

from railseg.ohl.config import MeasureConfig
from railseg.ohl.masts import find_masts


def _pole(x: float, y: float, height: float, rng: np.random.Generator) -> np.ndarray:
    z = np.linspace(-0.2, height, 40)
    ang = rng.uniform(0, 2 * np.pi, len(z))
    return np.column_stack([x + 0.1 * np.cos(ang), y + 0.1 * np.sin(ang), z])


def test_a_pole_out_of_reach_of_every_wire_is_no_mast():
    rng = np.random.default_rng(0)
    f = straight_frame(120)
    mast, lamp, other = (
        _pole(30, 3.0, 8.0, rng),
        _pole(60, -6.5, 8.0, rng),
        _pole(90, 9.0, 8.0, rng),
    )
    # the track's contact wire, and a wire of a track the rails did not show (at y = 10)
    x = np.arange(0, 120, 0.5)
    wires = np.vstack(
        [
            np.column_stack([x, 0.2 * np.sin(x / 10), np.full(len(x), 5.5)]),
            np.column_stack([x, np.full(len(x), 10.0), np.full(len(x), 5.5)]),
        ]
    )
    gx, gy = np.meshgrid(np.arange(0, 120, 0.5), np.arange(-12, 12, 0.5))
    ground = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, -0.3)])
    pts = np.vstack([mast, lamp, other])
    cfg = MeasureConfig()
    found = find_masts(pts, ground, [f], cfg, wires)
    at = sorted(round(m.xyz[0]) for m in found)
    assert at == [30, 90]  # the lamp post 6.5 m off holds no wire
    assert len(find_masts(pts, ground, [f], cfg)) == 3  # without the wires, every pole
