"""Railway furniture: overbridges, level crossings, platforms, noise barriers, fences.

Platform lamps and crossing posts are poles that are *not* catenary masts (code 65, own
instance, :mod:`synthetic.poles`); signals, lamp posts and the other lineside objects are placed
by :mod:`synthetic.lineside`.
"""

from __future__ import annotations

import numpy as np

from synthetic import poles as P
from synthetic.mesh import mat

UNCLASSIFIED, GROUND, BRIDGE = 1, 2, 17
PLATFORM_EDGE = 1.65  # platform edge from the track centre line (m)
PLATFORM_HEIGHT = 0.76  # platform surface above the rail top (m)


def _station(ctx, frac=(0.25, 0.75)) -> tuple[int, int]:
    ax = ctx.axes[0]
    m = len(ax.xyz)
    return 0, int(ctx.rng.integers(int(m * frac[0]), max(int(m * frac[1]), 1) + 1))


def _span(ctx, i: int, v: int, d: np.ndarray, reach: float = 30.0) -> tuple[float, float]:
    """Extent along direction ``d`` of the tracks crossing the line through axis i, vertex v."""
    p = ctx.axes[i].xyz[v, :2]
    ts = np.linspace(-reach, reach, int(2 * reach / 0.5) + 1)
    near = ctx.nearest_track(p + ts[:, None] * d)[0] < 0.8
    return float(ts[near].min()), float(ts[near].max())


def plan(ctx) -> None:
    """Place the bridge and level crossing first; masts keep out of them."""
    p, rng = ctx.params, ctx.rng
    plans: dict = {}
    if p.overbridge:
        i, v = _station(ctx)
        a = float(rng.uniform(-0.5, 0.5))
        n = ctx.axes[i].normals()[v]
        d = np.array([n[0] * np.cos(a) - n[1] * np.sin(a), n[0] * np.sin(a) + n[1] * np.cos(a)])
        plans["bridge"] = {"axis": i, "vertex": v, "dir": d.tolist(), "width": rng.uniform(8, 14)}
    if p.level_crossing:
        i, v = _station(ctx)
        plans["crossing"] = {"axis": i, "vertex": v, "width": float(rng.uniform(5, 8))}
    for item in plans.values():
        c = ctx.axes[item["axis"]].xyz[item["vertex"], :2]
        for t in np.linspace(-15, 15, 7):
            q = c + t * ctx.axes[item["axis"]].normals()[item["vertex"]]
            ctx.keepout.append((float(q[0]), float(q[1]), item["width"] / 2 + 3.0))
    ctx.truth["plan"] = plans


def _bridge(ctx, b: dict) -> None:
    p, ax = ctx.params, ctx.axes[b["axis"]]
    v, d = b["vertex"], np.asarray(b["dir"])
    lo, hi = _span(ctx, b["axis"], v, d)
    c = ax.xyz[v, :2]
    under = ax.xyz[v, 2] + (p.contact_height + p.system_height + 0.8 if p.electrified else 5.5)
    t = np.array([d[0], d[1], 0.0])
    n = np.array([-d[1], d[0], 0.0])
    mid = c + 0.5 * (lo + hi) * d
    half = 0.5 * (hi - lo) + 14.0
    ctx.mesh.boxes(
        [*mid, under + 0.6],
        np.stack([t, n, [0, 0, 1.0]]),
        [half, b["width"] / 2, 0.6],
        BRIDGE,
        0,
        mat("concrete"),
    )
    for end in (lo - 6.0, hi + 6.0):
        q = c + end * d
        zg = float(ctx.ground(q[None])[0])
        ctx.mesh.boxes(
            [*q, 0.5 * (zg - 0.5 + under)],
            np.stack([t, n, [0, 0, 1.0]]),
            [0.6, b["width"] / 2 - 0.5, 0.5 * (under - zg + 0.5)],
            UNCLASSIFIED,
            0,
            mat("concrete"),
        )
    b["deck_bottom"] = float(under)


def _crossing(ctx, cr: dict) -> None:
    ax = ctx.axes[cr["axis"]]
    v = cr["vertex"]
    n = ax.normals()[v]
    lo, hi = _span(ctx, cr["axis"], v, n)
    ts = np.arange(lo - 25.0, hi + 25.0, 1.0)
    xy = ax.xyz[v, :2] + ts[:, None] * n
    zr = ax.xyz[v, 2] - 0.012
    ramp = np.clip((np.maximum(lo - 2.5 - ts, ts - hi - 2.5)) / 15.0, 0, 1)
    z = (1 - ramp) * zr + ramp * (ctx.ground(xy) + 0.05)
    t3 = np.tile([ax.tangents()[v][0], ax.tangents()[v][1], 0.0], (len(ts), 1))
    w = cr["width"] / 2
    prof = [(-w, -0.3), (w, -0.3), (w, 0.0), (-w, 0.0)]
    ctx.mesh.sweep(
        np.column_stack([xy, z]),
        prof,
        GROUND,
        0,
        mat("asphalt"),
        side=t3,
        up=np.tile([0, 0, 1.0], (len(ts), 1)),
    )
    for end, sgn in ((lo - 4.0, 1), (hi + 4.0, -1)):
        q = ax.xyz[v, :2] + end * n + sgn * (w + 0.5) * ax.tangents()[v]
        inst, z0 = ctx.instance(), float(ctx.ground(q[None])[0])
        top = P.post(ctx.mesh, q, z0, 1.2, 0.08, P.POLE, inst)
        P.record(ctx, inst, "crossing_post", P.POLE, q, z0, top)


def _free_side(
    ctx, clearance: float, off: tuple[float, float], length: float, half_width: float = 0.0
):
    """An axis stretch and side where a strip at offset ``off`` is free of other tracks.

    The strip's centre line (and, with ``half_width``, its edges and quarter lines) must keep
    ``clearance`` from every track centre line, the strip stay clear of the tunnel if any.
    """
    rng = ctx.rng
    lat = np.linspace(-half_width, half_width, 5) if half_width > 0 else np.zeros(1)
    for _ in range(20):
        i = int(rng.integers(len(ctx.axes)))
        ax = ctx.axes[i]
        m = len(ax.xyz)
        ln = int(min(length, m - 2))
        v0 = int(rng.integers(0, max(m - ln, 1)))
        sgn = float(rng.choice([-1.0, 1.0]))
        o = float(rng.uniform(*off))
        vs = np.arange(v0, v0 + ln)
        xy = ax.xyz[vs, :2] + sgn * o * ax.normals()[vs]
        if len(vs) < 2:
            continue
        band = np.concatenate([xy + sgn * d * ax.normals()[vs] for d in lat])
        if ctx.nearest_track(band)[0].min() < clearance:
            continue
        if ctx.tunnel is not None and ctx.tunnel.contains(band, 3.0).any():
            continue
        return i, vs, sgn, o, xy
    return None


def clear_of_plans(ctx, xy: np.ndarray, w: float) -> np.ndarray:
    """Per point of a strip of half width ``w`` about ``xy``: off the bridge and the road."""
    ok = np.ones(len(xy), bool)
    for item in ctx.truth.get("plan", {}).values():
        ax = ctx.axes[item["axis"]]
        c = ax.xyz[item["vertex"], :2]
        d = np.asarray(item["dir"]) if "dir" in item else ax.normals()[item["vertex"]]
        rel = xy - c
        across = np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0])  # distance from the road/deck line
        ok &= across >= item["width"] / 2 + w + 3.0
    return ok


def _longest_run(ok: np.ndarray) -> slice:
    e = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    if not len(e):
        return slice(0, 0)
    k = int(np.argmax(e[1::2] - e[::2]))
    return slice(int(e[2 * k]), int(e[2 * k + 1]))


def _wall(ctx, xy, nrm, height: float, thick: float, code: int, material: str) -> None:
    z = ctx.ground(xy) - 0.2
    k = len(xy)
    prof = [(-thick / 2, 0), (thick / 2, 0), (thick / 2, height), (-thick / 2, height)]
    ctx.mesh.sweep(
        np.column_stack([xy, z]),
        prof,
        code,
        0,
        mat(material),
        side=np.column_stack([nrm, np.zeros(k)]),
        up=np.tile([0, 0, 1.0], (k, 1)),
    )


def add_all(ctx) -> None:
    """Bridge, crossing, platforms, barriers and fences as drawn."""
    p, rng, plans = ctx.params, ctx.rng, ctx.truth["plan"]
    if "bridge" in plans:
        _bridge(ctx, plans["bridge"])
    if "crossing" in plans:
        _crossing(ctx, plans["crossing"])
    if p.station:
        # the strip runs PLATFORM_EDGE .. PLATFORM_EDGE + w from its own track; every point
        # of it keeps PLATFORM_EDGE from every track, so it stands beside an outer track
        w = float(rng.uniform(4, 8))
        o = PLATFORM_EDGE + w / 2
        got = _free_side(ctx, PLATFORM_EDGE - 0.01, (o, o), rng.uniform(100, 200), w / 2)
        if got:  # a bridge or road over the strip cuts it: keep the longest clear part
            run = _longest_run(clear_of_plans(ctx, got[4], w / 2))
            got = (*got[:4], got[4][run], got[1][run]) if run.stop - run.start >= 40 else None
        if got:
            i, _, sgn, o, xy, vs = got
            ax = ctx.axes[i]
            ph = PLATFORM_HEIGHT
            prof = [(-w / 2, -1.2), (w / 2, -1.2), (w / 2, ph), (-w / 2, ph)]
            path = np.column_stack([xy, ax.xyz[vs, 2]])
            side = np.column_stack([ax.normals()[vs], np.zeros(len(vs))])
            ctx.mesh.sweep(
                path,
                prof,
                UNCLASSIFIED,
                0,
                mat("concrete"),
                side=side,
                up=np.tile([0, 0, 1.0], (len(vs), 1)),
            )
            for k in range(5, len(vs) - 5, int(rng.uniform(20, 30))):
                # lamps stand on the platform surface, 4-4.6 m tall above it
                q = xy[k] + sgn * 0.3 * w * ax.normals()[vs[k]]
                inst, z0 = ctx.instance(), float(ax.xyz[vs[k], 2] + ph)
                arm = -sgn * ax.normals()[vs[k]]  # over the platform edge
                top = P.lamp_post(ctx.mesh, q, z0, float(rng.uniform(4.0, 4.6)), arm, inst, 0.06)
                P.record(ctx, inst, "platform_lamp", P.POLE, q, z0, top)
            for k in range(0, len(vs), 5):  # later objects keep off the platform
                ctx.keepout.append((float(xy[k, 0]), float(xy[k, 1]), w / 2 + 0.5))
            ctx.truth["platform"] = {
                "axis": i,
                "v0": int(vs[0]),
                "v1": int(vs[-1]),
                "width": w,
                "side": sgn,
                "offset": o,
                "edge": PLATFORM_EDGE,
                "height": ph,
            }
    if p.noise_barrier:
        got = _free_side(ctx, 4.0, (4.5, 6.0), rng.uniform(60, 250))
        if got:
            _wall(
                ctx,
                got[4],
                ctx.axes[got[0]].normals()[got[1]],
                rng.uniform(2, 4),
                0.25,
                UNCLASSIFIED,
                "concrete",
            )
    if p.fence:
        for _ in range(int(rng.integers(1, 3))):
            got = _free_side(ctx, 6.0, (7.0, 12.0), rng.uniform(80, 400))
            if got:
                _wall(
                    ctx,
                    got[4],
                    ctx.axes[got[0]].normals()[got[1]],
                    rng.uniform(1.5, 2.0),
                    0.05,
                    UNCLASSIFIED,
                    "fence",
                )
