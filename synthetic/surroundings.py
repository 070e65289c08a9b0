"""Terrain (embankment or cutting against a relief), buildings; furniture, lineside objects and
vegetation (:mod:`synthetic.vegetation`) in that order."""

from __future__ import annotations

import numpy as np

from synthetic import furniture, lineside, track, vegetation
from synthetic.mesh import mat

GROUND, BUILDING = 2, 6


def terrain(ctx):
    """Mesh the terrain over the extent and return its height function (N, 2) -> (N,)."""
    p, rng = ctx.params, ctx.rng
    depth = track.formation_depth(p)
    flat = p.sleeper_length / 2 + p.ballast_shoulder + 1.5 * (depth - p.rail_height) + 0.8
    k = 6
    wl = rng.uniform(60.0, 400.0, k)
    ang = rng.uniform(0, 2 * np.pi, k)
    ph = rng.uniform(0, 2 * np.pi, k)
    amp = p.terrain_relief * rng.uniform(0.3, 1.0, k) / np.sqrt(k / 2)
    wave = np.column_stack([np.cos(ang), np.sin(ang)]) * (2 * np.pi / wl)[:, None]

    def height(xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, float).reshape(-1, 2)
        d, zf = ctx.track_distance(xy)
        zf = zf - depth
        nat = zf + p.terrain_offset + (np.sin(xy @ wave.T + ph) * amp).sum(1)
        run = np.maximum(d - flat, 0.0) * (1.0 / p.embankment_slope)
        return np.where(nat < zf, np.maximum(nat, zf - run), np.minimum(nat, zf + run))

    x0, y0, x1, y1 = ctx.extent
    res = max(p.terrain_res, np.sqrt((x1 - x0) * (y1 - y0) / 1.5e6))
    x = np.linspace(x0, x1, int(np.ceil((x1 - x0) / res)) + 1)
    y = np.linspace(y0, y1, int(np.ceil((y1 - y0) / res)) + 1)
    gx, gy = np.meshgrid(x, y, indexing="ij")
    z = height(np.column_stack([gx.ravel(), gy.ravel()])).reshape(gx.shape)
    z += rng.normal(0, 0.02, z.shape)  # micro relief
    ctx.mesh.heightfield(x, y, z, GROUND, mat("soil"))
    ctx.truth["terrain"] = {"offset": p.terrain_offset, "relief": p.terrain_relief, "res": res}
    return height


def plan_keepouts(ctx) -> None:
    """Choose where bridges and level crossings go, so that masts keep clear of them."""
    furniture.plan(ctx)


def _random_xy(ctx, n: int) -> np.ndarray:
    x0, y0, x1, y1 = ctx.extent
    return np.column_stack([ctx.rng.uniform(x0, x1, n), ctx.rng.uniform(y0, y1, n)])


def buildings(ctx) -> None:
    """Boxes with flat or gable roofs, outside the railway strip."""
    p, rng = ctx.params, ctx.rng
    placed = 0
    for _ in range(20 * max(p.n_buildings, 0)):
        if placed >= p.n_buildings:
            break
        c = _random_xy(ctx, 1)[0]
        w, ln, h = rng.uniform(6, 16), rng.uniform(8, 30), rng.uniform(3, 12)
        if not ctx.free(c, 10.0 + 0.5 * np.hypot(w, ln))[0]:
            continue
        _, ai, vi = ctx.nearest_track(c)
        t = ctx.axes[int(ai[0])].tangents()[int(vi[0])]
        if rng.random() < 0.4:
            a = rng.uniform(0, np.pi)
            t = np.array([np.cos(a), np.sin(a)])
        box(ctx, c, t, w, ln, h, gable=bool(rng.random() < 0.5))
        ctx.keepout.append((float(c[0]), float(c[1]), 0.5 * float(np.hypot(w, ln))))
        placed += 1
    ctx.truth["n_buildings"] = placed


def box(ctx, c, t2, w: float, ln: float, h: float, gable: bool = False, code: int = BUILDING):
    """A building of footprint ``ln`` x ``w`` along ``t2``, standing on the terrain."""
    t = np.array([t2[0], t2[1], 0.0])
    n = np.array([-t2[1], t2[0], 0.0])
    corners = [c + a * ln / 2 * t2 + b * w / 2 * n[:2] for a in (-1, 1) for b in (-1, 1)]
    z0 = float(ctx.ground(np.array(corners)).min()) - 0.5
    ctx.mesh.boxes(
        [*c, z0 + h / 2],
        np.stack([t, n, [0, 0, 1.0]]),
        [ln / 2, w / 2, h / 2],
        code,
        0,
        mat("roof"),
    )
    if gable:
        ridge = float(ctx.rng.uniform(1.5, 4.0))
        path = np.array([[*(c - ln / 2 * t2), z0 + h], [*(c + ln / 2 * t2), z0 + h]])
        prof = [(-w / 2, 0.0), (w / 2, 0.0), (0.0, ridge)]
        ctx.mesh.sweep(
            path,
            prof,
            code,
            0,
            mat("roof"),
            side=np.tile(n, (2, 1)),
            up=np.tile([0, 0, 1.0], (2, 1)),
        )


def add_surroundings(ctx) -> None:
    """Everything beside the railway."""
    furniture.add_all(ctx)
    lineside.add_all(ctx)
    buildings(ctx)
    vegetation.scattered(ctx)
    vegetation.lineside(ctx)
