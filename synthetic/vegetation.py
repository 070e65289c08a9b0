"""Trees and shrubs: solid, irregular crowns of porous lobes, away from and next to the track.

A crown is a union of 5-9 overlapping ellipsoid lobes, each with a rough surface (every vertex
radius scaled by 0.75-1) and all inside the crown's envelope, in the porous vegetation
material: an ALS pulse or a train-LiDAR ray passes a lobe surface with the material's porosity,
so returns come from the outside and from inside the crown (several returns per pulse), not
from nested smooth shells. Shrubs are 2-4 such lobes. Codes: 5 high vegetation (trunk and
crown), 3/4 low/medium vegetation (shrubs under / over 1 m tall).

Scattered trees keep 5 m + crown radius from every track centre line, scattered shrubs
3.8 m + radius. Lineside plants (``lineside_veg_per_100m`` per 100 m of track) stand with the
nearest edge of their crown 2-5 m from the outer rail, 40 % of them small trees.
"""

from __future__ import annotations

import numpy as np

from synthetic.mesh import ellipsoid_vertices, mat

LOW_VEG, MED_VEG, HIGH_VEG = 3, 4, 5
LINESIDE_GAP = (2.0, 5.0)  # m from the outer rail to the nearest crown edge


def _lobes(ctx, c, radii, nlobes, spread, code) -> None:
    """``nlobes[j]`` rough lobes per plant j about centre ``c[j]`` with radii ``radii[j]``."""
    rng = ctx.rng
    idx = np.repeat(np.arange(len(c)), nlobes)
    n = len(idx)
    if not n:
        return
    d = rng.normal(size=(n, 3))
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
    r = radii[idx]
    f = rng.uniform(0.0, spread, (n, 1))  # lobe centre, as a fraction of the envelope
    off = d * f * r
    # lobe radii (1 - f) * 0.6-0.85, per axis x 0.9-1, per vertex x 0.75-1: every lobe stays
    # inside the plant's envelope, so its crown radius bounds the crown
    lob = r * (1 - f) * rng.uniform(0.6, 0.85, (n, 1)) * rng.uniform(0.9, 1.0, (n, 3))
    rough = rng.uniform(0.75, 1.0, (n, ellipsoid_vertices()))
    codes = np.broadcast_to(np.asarray(code), (len(c),))[idx]
    ctx.mesh.ellipsoids(c[idx] + off, lob, codes, 0, mat("vegetation"), rough=rough)


def trees(ctx, xy: np.ndarray, crown: np.ndarray, trunk: np.ndarray) -> None:
    """Trees at ``xy``: a trunk of ``trunk`` m under a lobed crown of radius ``crown``."""
    rng = ctx.rng
    if not len(xy):
        return
    zg = ctx.ground(xy)
    ctx.mesh.cylinders(
        np.column_stack([xy, zg - 0.2]),
        trunk + 0.2 + crown,
        0.25,
        0.12,
        HIGH_VEG,
        0,
        mat("wood"),
        6,
    )
    ch = crown * rng.uniform(1.0, 1.8, len(xy))
    c = np.column_stack([xy, zg + trunk + ch])
    _lobes(ctx, c, np.column_stack([crown, crown, ch]), rng.integers(5, 10, len(xy)), 0.5, HIGH_VEG)


def shrubs(ctx, xy: np.ndarray, r: np.ndarray) -> None:
    """Shrubs of radius ``r`` at ``xy``: 2-4 lobes, low or medium vegetation by height."""
    rng = ctx.rng
    if not len(xy):
        return
    h = r * rng.uniform(0.5, 1.2, len(xy))
    code = np.where(2 * h < 1.0, LOW_VEG, MED_VEG)
    c = np.column_stack([xy, ctx.ground(xy) + 0.7 * h])
    _lobes(ctx, c, np.column_stack([r, r, h]), rng.integers(2, 5, len(xy)), 0.4, code)


def _random_xy(ctx, n: int) -> np.ndarray:
    x0, y0, x1, y1 = ctx.extent
    return np.column_stack([ctx.rng.uniform(x0, x1, n), ctx.rng.uniform(y0, y1, n)])


def scattered(ctx) -> None:
    """Trees and shrubs at random over the extent, away from the tracks."""
    p, rng = ctx.params, ctx.rng
    x0, y0, x1, y1 = ctx.extent
    ha = (x1 - x0) * (y1 - y0) / 1e4
    xy = _random_xy(ctx, int(rng.poisson(p.trees_per_ha * ha)))
    crown = rng.uniform(1.5, 4.5, len(xy))
    keep = ctx.free(xy, 1.0) & (ctx.track_distance(xy)[0] > 5.0 + crown)
    xy, crown = xy[keep], crown[keep]
    trees(ctx, xy, crown, rng.uniform(2.0, 8.0, len(xy)))
    xy = _random_xy(ctx, int(rng.poisson(p.shrubs_per_ha * ha)))
    r = rng.uniform(0.4, 1.8, len(xy))
    keep = ctx.free(xy, 1.0) & (ctx.track_distance(xy)[0] > 3.8 + r)
    shrubs(ctx, xy[keep], r[keep])


def lineside(ctx) -> None:
    """Plants whose nearest crown edge is 2-5 m from the outer rail, clear of masts and poles."""
    p, rng = ctx.params, ctx.rng
    length = sum(float(a.s[-1] - a.s[0]) for a in ctx.axes if len(a.s) > 1)
    n = int(rng.poisson(max(p.lineside_veg_per_100m, 0.0) * length / 100.0))
    if not n:
        ctx.truth["lineside_vegetation"] = {"trees": 0, "shrubs": 0}
        return
    want, n = n, 3 * n  # candidates; the first ``want`` that fit are planted
    tree = rng.random(n) < 0.4
    r = np.where(tree, rng.uniform(1.0, 3.0, n), rng.uniform(0.5, 1.5, n))
    rail = 0.5 * (p.gauge + p.rail_head_width)  # outer rail from the centre line
    ai = rng.integers(len(ctx.axes), size=n)
    xy = np.zeros((n, 2))
    for k in range(n):
        ax = ctx.axes[int(ai[k])]
        v = int(rng.integers(len(ax.xyz)))
        off = rail + rng.uniform(*LINESIDE_GAP) + r[k]
        xy[k] = ax.xyz[v, :2] + float(rng.choice([-1.0, 1.0])) * off * ax.normals()[v]
    gap = ctx.nearest_track(xy)[0] - rail - r
    keep = (gap >= LINESIDE_GAP[0] - 1e-6) & (gap <= LINESIDE_GAP[1] + 1e-6) & ctx.free(xy, 0.0)
    masts = np.array([m["xy"] for m in ctx.truth.get("masts", [])]).reshape(-1, 2)
    things = np.array([q["xy"] for q in ctx.truth.get("poles", [])]).reshape(-1, 2)
    for q in np.concatenate([masts, things]):
        keep &= np.hypot(*(xy - q).T) >= r + 0.8
    keep &= np.cumsum(keep) <= want
    t, s = keep & tree, keep & ~tree
    trees(ctx, xy[t], r[t], rng.uniform(1.5, 5.0, int(t.sum())))
    shrubs(ctx, xy[s], r[s])
    ctx.truth["lineside_vegetation"] = {
        "trees": int(t.sum()),
        "shrubs": int(s.sum()),
        "gap_m": [float(g) for g in gap[keep]],
    }
