"""Where lineside objects go: signals, lamp posts, telegraph and lighting poles, cabinets, troughs.

The shapes are in :mod:`synthetic.poles` (with their LAS codes). Each object keeps its own
clearance from every track centre line and the scene's keep-out zones (masts, bridge, road,
buildings), and adds a keep-out of its own. Every object is recorded in the truth: poles and
signals in ``truth["poles"]`` (instance, kind, code, xy, height above its base), cabinets in
``truth["cabinets"]``, troughs in ``truth["cable_troughs"]``.
"""

from __future__ import annotations

import numpy as np

from synthetic import lookalikes
from synthetic import poles as P
from synthetic.furniture import clear_of_plans
from synthetic.siting import ground as _ground
from synthetic.siting import roomy as _roomy
from synthetic.siting import spot
from synthetic.wire import Wire

#: signal kind -> (chance, offset range from the track centre line (m), height range (m))
SIGNALS = {
    "post_signal": (0.5, (2.6, 3.4), (3.5, 6.0)),
    "dwarf_signal": (0.25, (2.0, 2.5), (0.4, 0.7)),
    "speed_board": (0.25, (2.5, 3.2), (2.0, 3.2)),
}


def draw_params(rng: np.random.Generator, randomise: bool = False) -> dict:
    """The lineside fields of :class:`synthetic.scene.SceneParams` (README, Realism table).

    ``randomise`` draws each across its whole range, signals and lamp posts included.
    """
    if randomise:
        return dict(
            telegraph_line=bool(rng.random() < 0.5),
            pole_spacing=float(rng.uniform(30.0, 70.0)),
            n_lighting_poles=int(rng.integers(0, 7)),
            n_cabinets=int(rng.integers(0, 9)),
            cable_trough=bool(rng.random() < 0.5),
            lineside_veg_per_100m=float(rng.uniform(0.0, 6.0)),
            n_signals=int(rng.integers(0, 9)),
            lamp_posts=bool(rng.random() < 0.5),
        )
    return dict(
        telegraph_line=bool(rng.random() < 0.3),
        pole_spacing=float(rng.uniform(40.0, 60.0)),
        n_lighting_poles=int(rng.poisson(0.8)),
        n_cabinets=int(rng.poisson(2.0)),
        cable_trough=bool(rng.random() < 0.5),
        lineside_veg_per_100m=float(rng.uniform(0.0, 3.0)),
    )


def signals(ctx, n: int) -> None:
    """``n`` signals of the kinds in :data:`SIGNALS` beside the tracks, facing the trains."""
    rng, kinds = ctx.rng, list(SIGNALS)
    chance = np.array([SIGNALS[k][0] for k in kinds])
    for _ in range(n):
        kind = kinds[int(rng.choice(len(kinds), p=chance / chance.sum()))]
        _, off, hr = SIGNALS[kind]
        got = spot(ctx, off, off[0] - 0.3, 0.6)
        if got is None:
            continue
        xy, t2, _, _ = got
        t2 = t2 * float(rng.choice([-1.0, 1.0]))  # which running direction it governs
        inst, z0, h = ctx.instance(), _ground(ctx, xy), float(rng.uniform(*hr))
        if kind == "post_signal":
            top = P.post_signal(ctx.mesh, xy, z0, t2, h, int(rng.integers(2, 5)), inst)
        elif kind == "dwarf_signal":
            top = P.dwarf_signal(ctx.mesh, xy, z0, t2, h, inst)
        else:
            top = P.speed_board(ctx.mesh, xy, z0, t2, h, inst)
        ctx.keepout.append((float(xy[0]), float(xy[1]), 0.6))
        P.record(ctx, inst, kind, P.SIGNAL, xy, z0, top)


def lamp_posts(ctx, n: int) -> None:
    """``n`` stand-alone lamp posts 5-8 m from the nearest track, 5-8 m tall."""
    rng = ctx.rng
    for _ in range(n):
        got = spot(ctx, (5.0, 8.0), 4.5, 0.8)
        if got is None:
            continue
        xy, t2, _, _ = got
        inst, z0 = ctx.instance(), _ground(ctx, xy)
        _, ai, vi = ctx.nearest_track(xy)
        arm = ctx.axes[int(ai[0])].xyz[int(vi[0]), :2] - xy  # the arm reaches over the track
        top = P.lamp_post(ctx.mesh, xy, z0, float(rng.uniform(5.0, 8.0)), arm, inst)
        ctx.keepout.append((float(xy[0]), float(xy[1]), 1.0))
        P.record(ctx, inst, "lamp", P.POLE, xy, z0, top)


def lighting_poles(ctx, n: int, rng=None) -> None:
    """``n`` tall lighting poles (10-16 m) with a cross arm, 3.5-6 m from a track."""
    rng = ctx.rng if rng is None else rng
    for _ in range(n):
        got = spot(ctx, (3.5, 6.0), 3.2, 1.0, rng=rng)
        if got is None:
            continue
        xy, t2, _, _ = got
        inst, z0 = ctx.instance(), _ground(ctx, xy)
        h = float(rng.uniform(10.0, 16.0))
        top = P.lighting_pole(ctx.mesh, xy, z0, h, t2, int(rng.integers(1, 4)), inst)
        ctx.keepout.append((float(xy[0]), float(xy[1]), 1.5))
        P.record(ctx, inst, "lighting", P.POLE, xy, z0, top)


def telegraph_line(ctx, rng=None) -> None:
    """Telegraph poles every ``pole_spacing`` m, 6-10 m beside one axis, wired pole to pole."""
    p, rng = ctx.params, ctx.rng if rng is None else rng
    off = float(rng.uniform(6.0, 10.0))
    cands = [
        (int((ctx.nearest_track(a.xyz[:, :2] + s * off * a.normals())[0] >= 5.0).sum()), i, s)
        for i, a in enumerate(ctx.axes)
        for s in (-1.0, 1.0)
    ]
    good = [c for c in cands if c[0] >= 0.8 * max(c[0] for c in cands)]
    _, i, sgn = good[int(rng.integers(len(good)))]
    ax = ctx.axes[i]
    h, arms = float(rng.uniform(6.5, 8.5)), int(rng.integers(1, 4))
    sag, diam = float(rng.uniform(0.2, 0.6)), float(rng.uniform(0.003, 0.006))
    step = max(int(round(p.pole_spacing / max(float(np.median(np.diff(ax.s))), 1e-3))), 5)
    prev, placed = None, 0
    for v in range(int(rng.integers(2, step)), len(ax.xyz) - 2, step):
        xy = ax.xyz[v, :2] + sgn * off * ax.normals()[v]
        if ctx.nearest_track(xy)[0][0] < 5.0 or not _roomy(ctx, xy, 0.5):
            prev = None
            continue
        inst, z0 = ctx.instance(), _ground(ctx, xy)
        tips = P.telegraph_pole(ctx.mesh, xy, z0, h, ax.normals()[v], arms, inst)
        ctx.keepout.append((float(xy[0]), float(xy[1]), 1.0))
        P.record(ctx, inst, "telegraph", P.POLE, xy, z0, z0 + h)
        if prev is not None:
            for a, b in zip(prev, tips, strict=True):
                ctx.wires.append(Wire(_sagged(a, b, sag), 13, diam, "telegraph"))
        prev, placed = tips, placed + 1
    ctx.truth["telegraph_line"] = {"axis": i, "side": sgn, "offset": off, "poles": placed}


def _sagged(a: np.ndarray, b: np.ndarray, sag: float) -> np.ndarray:
    n = max(int(np.linalg.norm(b - a)), 2) + 1
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = a + t * (b - a)
    pts[:, 2] -= 4 * sag * (t * (1 - t))[:, 0]
    return pts


def cabinets(ctx, n: int) -> None:
    """``n`` relay cabinets 3.5-6 m from a track, alone or in a row of 2-3."""
    rng = ctx.rng
    for _ in range(n):
        size = (
            float(rng.uniform(0.8, 3.0)),
            float(rng.uniform(0.5, 1.0)),
            float(rng.uniform(1.2, 2.2)),
        )
        got = spot(ctx, (3.5, 6.0), 3.3, 0.5 + size[0])
        if got is None:
            continue
        xy, t2, _, _ = got
        for k in range(int(rng.integers(1, 4)) if rng.random() < 0.3 else 1):
            q = xy + k * (size[0] + 0.3) * t2
            if ctx.nearest_track(q)[0][0] < 3.3:
                break
            inst, z0 = ctx.instance(), _ground(ctx, q)
            top = P.cabinet(ctx.mesh, q, z0, t2, size, inst)
            ctx.truth.setdefault("cabinets", []).append(
                {
                    "instance": inst,
                    "code": P.CABINET,
                    "xy": [float(q[0]), float(q[1])],
                    "size": list(size),
                    "base": z0,
                    "top": top,
                }
            )
        ctx.keepout.append((float(xy[0]), float(xy[1]), 0.5 * size[0] + 0.5))


def cable_trough(ctx) -> None:
    """A concrete trough along one side of an axis, beyond the ballast, around the masts."""
    rng = ctx.rng
    bw = float(ctx.truth.get("ballast_half_width", 1.8))
    off = float(rng.uniform(bw + 0.4, bw + 2.0))
    width, top = float(rng.uniform(0.3, 0.6)), float(rng.uniform(0.05, 0.25))
    masts = np.array([m["xy"] for m in ctx.truth.get("masts", [])]).reshape(-1, 2)
    cands = []
    for i, ax in enumerate(ctx.axes):  # an outer side: the trough runs on its free part
        for sgn in (-1.0, 1.0):
            xy = ax.xyz[:, :2] + sgn * off * ax.normals()
            ok = ctx.nearest_track(xy)[0] >= off - 0.05  # not over another track
            ok &= clear_of_plans(ctx, xy, width / 2)
            for q in masts:
                ok &= np.hypot(*(xy - q).T) >= 0.7
            if ctx.tunnel is not None:
                ok &= ~ctx.tunnel.contains(xy, 1.0)
            cands.append((int(ok.sum()), i, sgn, xy, ok))
    best = max(c[0] for c in cands)
    good = [c for c in cands if c[0] >= 0.8 * best]
    _, i, sgn, xy, ok = good[int(rng.integers(len(good)))]
    ax = ctx.axes[i]
    runs = []
    e = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    side = np.column_stack([ax.normals(), np.zeros(len(xy))])
    for a, b in zip(e[::2], e[1::2], strict=True):
        if b - a >= 3:
            path = np.column_stack([xy[a:b], ctx.ground(xy[a:b])])
            P.trough(ctx.mesh, path, side[a:b], width, top)
            runs.append([int(a), int(b - 1)])
    ctx.truth["cable_troughs"] = [
        {
            "axis": i,
            "side": sgn,
            "offset": off,
            "width": width,
            "top": top,
            "runs": runs,
            "code": P.TROUGH,
        }
    ]


def add_all(ctx) -> None:
    """Every lineside object the scene parameters ask for."""
    p = ctx.params
    if p.cable_trough:
        cable_trough(ctx)
    signals(ctx, max(int(p.n_signals), 0))
    if p.lamp_posts:
        lamp_posts(ctx, int(ctx.rng.integers(2, 6)))
    lighting_poles(ctx, max(int(p.n_lighting_poles), 0))
    cabinets(ctx, max(int(p.n_cabinets), 0))
    if p.telegraph_line:
        telegraph_line(ctx)
    spec = lookalikes.of(ctx)
    if spec is not None:  # look-alikes of masts, from their own generator
        lookalikes.add(ctx, spec)
        lighting_poles(ctx, spec.counts.get("lighting", 0), spec.rng)
        if spec.counts.get("telegraph", 0) and not p.telegraph_line:
            telegraph_line(ctx, spec.rng)
        spec.record(ctx)
