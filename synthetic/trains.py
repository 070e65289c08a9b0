"""Parked trains: cars of rigid bodies on two bogies, standing on a track.

A train is 2-8 cars of one kind (:data:`KINDS`, dimensions approximate, after UIC 505-1
loading-gauge bodies: passenger coaches 24-26.4 m, freight wagons 14-20 m, about 2.9 m wide
and up to 4.05 m above the rail top). Each car body is a box along the chord between its ends
(so it cuts the inside of a curve as a real one does), rolled with the cant, with a roof, an
underframe and two bogies. Everything of one train carries LAS code :data:`TRAIN` (a LAS 1.4
user code, not a railway class) and one instance id. The train hides the rails beneath it
from the air. Trains stand only on tracks named in ``SceneParams.train_tracks`` (default:
corridor tracks and sidings, never a trip network's tracks, where the train runs), clear of
turnouts and level crossings. Trips place their parked and passing trains themselves, from
:func:`car_mesh` and :func:`car_frames` (:mod:`synthetic.trip_trains`).
"""

from __future__ import annotations

import numpy as np

from synthetic.mesh import mat
from synthetic.track import cant_base, track_frames

TRAIN = 69
#: kind -> (car length range m, body bottom, body top above rail top, half width)
KINDS = {
    "passenger": ((24.0, 26.4), 1.1, 4.05, 1.45),
    "freight": ((14.0, 20.0), 0.95, 3.7, 1.4),
}
GAP = 0.8  # m between car bodies


def _allowed(ctx) -> list[int]:
    names = ctx.params.train_tracks
    if names is None:
        return [
            i
            for i, a in enumerate(ctx.axes)
            if a.name.startswith(("track", "siding")) or not a.name
        ]
    return [i for i, a in enumerate(ctx.axes) if a.name in set(names)]


def _busy(ctx, i: int) -> list[tuple[float, float]]:
    """Arc-length intervals of axis ``i`` where no train may stand."""
    ax, out = ctx.axes[i], []
    for t in ctx.turnouts:
        if t["main"] == i:
            a, b = sorted(
                (t["toe_s"] - t["dirn"] * 10, t["toe_s"] + t["dirn"] * (t["u_split"] + 25))
            )
            out.append((a, b))
        if t["div"] == i:
            sd = t["_s_div"]
            out.append(tuple(sorted((sd[0], float(np.interp(40.0, t["_u"], sd))))))
    for item in ctx.truth.get("plan", {}).values():
        if item.get("axis") == i and "vertex" in item:
            s = ax.s[item["vertex"]]
            out.append((s - item["width"] / 2 - 5, s + item["width"] / 2 + 5))
    return out


def add_parked(ctx) -> None:
    """``params.parked_trains`` trains on allowed tracks (generator jumped off the scene's)."""
    from synthetic.tunnel import side_rng

    n = int(ctx.params.parked_trains)
    ctx.truth["trains"] = []
    allowed = _allowed(ctx)
    if n <= 0 or not allowed:
        return
    g = side_rng(ctx.rng, 4)
    used: dict[int, list] = {}
    for _ in range(n):
        kind = str(g.choice(list(KINDS)))
        (l0, l1), z0, z1, hw = KINDS[kind]
        lengths = g.uniform(l0, l1) * np.ones(int(g.integers(2, 9)))
        total = float(lengths.sum() + GAP * (len(lengths) - 1))
        for _try in range(20):
            i = int(g.choice(allowed))
            s = ctx.axes[i].s
            if s[-1] < total + 20:
                continue
            a = float(g.uniform(5, s[-1] - total - 5))
            bad = _busy(ctx, i) + used.get(i, [])
            if any(a < q1 and a + total > q0 for q0, q1 in bad):
                continue
            used.setdefault(i, []).append((a - 5, a + total + 5))
            inst = ctx.instance()
            starts = a + np.concatenate([[0.0], np.cumsum(lengths[:-1] + GAP)])
            for c0, ln in zip(starts, lengths, strict=True):
                _car(ctx, i, c0, ln, z0, z1, hw, inst)
            ctx.truth["trains"].append(
                {
                    "axis": i,
                    "s0": a,
                    "s1": a + total,
                    "kind": kind,
                    "cars": len(lengths),
                    "instance": inst,
                }
            )
            break


def _car(ctx, i: int, s0: float, ln: float, z0: float, z1: float, hw: float, inst: int) -> None:
    ax, p = ctx.axes[i], ctx.params
    s = ax.s
    _, side, up = track_frames(ax.xyz, ax.cant, ax.normals(), cant_base(p.gauge))

    def at(q, arr):
        return np.array([np.interp(q, s, arr[:, k]) for k in range(3)])

    ends = [at(q, ax.xyz) for q in (s0 + 2.5, s0 + ln - 2.5)]  # bogie centres
    t = ends[1] - ends[0]
    t /= np.linalg.norm(t)
    sd = at(s0 + ln / 2, side)
    u = np.cross(t, sd)
    u /= np.linalg.norm(u)
    sd = np.cross(u, t)
    fr = np.stack([t, sd, u])
    mid = 0.5 * (ends[0] + ends[1])
    steel = mat("steel")
    for zc, a, b, c in _parts(ln, z0, z1, hw):
        ctx.mesh.boxes(mid + zc * u, fr, [a, b, c], TRAIN, inst, steel)
    for e in ends:  # bogies: frame over the wheels, which stand on the rails
        for zc, half in BOGIE:
            ctx.mesh.boxes(e + zc * u, fr, half, TRAIN, inst, steel)


#: bogie boxes: (centre above the rail top, half sizes): frame, then wheel sets
BOGIE = ((0.55, [1.35, 1.05, 0.35]), (0.45, [0.45, 0.78, 0.44]))


def _parts(ln: float, z0: float, z1: float, hw: float) -> list[tuple[float, ...]]:
    """Car body boxes: (centre up, half length, half width, half height)."""
    return [
        ((z0 + z1 - 0.25) / 2, ln / 2, hw, (z1 - 0.25 - z0) / 2),  # body
        (z1 - 0.125, ln / 2 - 1.0, hw - 0.35, 0.125),  # roof
        (z0 - 0.25, ln / 2 - 5.0, hw - 0.3, 0.25),  # underframe equipment
    ]


def car_mesh(kind: str, ln: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of one car of ``kind``, ``ln`` m long, in its own frame: x along
    the chord between the bogie centres, y left, z up, origin on the rail top midway."""
    from synthetic.mesh import MeshBuilder

    _, z0, z1, hw = KINDS[kind]
    mb, eye = MeshBuilder(), np.eye(3)
    for zc, a, b, c in _parts(ln, z0, z1, hw):
        mb.boxes([0.0, 0.0, zc], eye, [a, b, c], TRAIN)
    for x in (-(ln / 2 - 2.5), ln / 2 - 2.5):
        for zc, half in BOGIE:
            mb.boxes([x, 0.0, zc], eye, half, TRAIN)
    m = mb.build()
    return m.vertices, m.triangles


def car_frames(
    ax, s0: np.ndarray, ln: float, gauge: float, side: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Frames of cars ``ln`` m long starting at arc lengths ``s0`` (K,) of axis ``ax``, placed
    as :func:`add_parked` places them: centres (K, 3) and rotations (K, 3, 3) whose columns are
    the car's x (chord), y (left, rolled by the cant) and z (up). ``side``: the axis's side
    vectors (:func:`synthetic.track.track_frames`), if already known."""
    s = ax.s
    if side is None:
        _, side, _ = track_frames(ax.xyz, ax.cant, ax.normals(), cant_base(gauge))

    def at(q, arr):
        return np.stack([np.interp(q, s, arr[:, k]) for k in range(3)], -1)

    e0, e1 = at(s0 + 2.5, ax.xyz), at(s0 + ln - 2.5, ax.xyz)
    t = _unit(e1 - e0)
    u = _unit(np.cross(t, at(s0 + ln / 2, side)))
    return 0.5 * (e0 + e1), np.stack([t, np.cross(u, t), u], -1)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)
