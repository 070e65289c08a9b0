"""Where a lineside object may stand: a spot beside a track, clear of tracks and keep-outs."""

from __future__ import annotations

import numpy as np


def spot(ctx, off: tuple[float, float], clearance: float, room: float, tries: int = 40, rng=None):
    """A point ``off`` m beside a random track vertex that keeps ``clearance`` from every track
    centre line and ``room`` from every keep-out centre beyond its radius; None if none found.

    Returns (xy, tangent, axis, vertex). ``rng`` defaults to the scene's.
    """
    rng = ctx.rng if rng is None else rng
    for _ in range(tries):
        i = int(rng.integers(len(ctx.axes)))
        ax = ctx.axes[i]
        m = len(ax.xyz)
        if m < 8:
            continue
        v = int(rng.integers(3, m - 3))
        sgn = float(rng.choice([-1.0, 1.0]))
        xy = ax.xyz[v, :2] + sgn * float(rng.uniform(*off)) * ax.normals()[v]
        if ctx.nearest_track(xy)[0][0] < clearance or not roomy(ctx, xy, room):
            continue
        return xy, ax.tangents()[v], i, v
    return None


def roomy(ctx, xy, room: float) -> bool:
    ok = bool(ctx.free(xy, 0.0)[0])
    for x, y, r in ctx.keepout:
        ok &= bool(np.hypot(xy[0] - x, xy[1] - y) >= r + room)
    return ok


def ground(ctx, xy) -> float:
    return float(ctx.ground(np.asarray(xy, float)[None])[0])
