"""A railway bridge: the tracks on a deck over a road or a stream, with parapets.

``SceneParams.railway_bridge`` asks for one on axis 0 (position from a generator jumped off
the scene's, clear of the overbridge, level crossing, tunnel and turnouts). The terrain under
the span is lowered to the road (5.0-6.5 m below the rail top, 1:1 cut slopes) or the stream
bed (2.5-4 m); the deck (code 17, bridge deck) carries the ballast of every track there, with
parapets (17) 1.0-1.2 m above the deck edges and abutments (17, the bridge); the road
surface ground (2) and the water surface water (9). Masts, poles and trees keep out of the gap.
"""

from __future__ import annotations

import numpy as np

from synthetic.mesh import mat
from synthetic.track import formation_depth

DECK, ABUTMENT, GROUND, WATER = 17, 17, 2, 9


def plan(ctx) -> None:
    """Choose the bridge, lower the terrain in the gap (mesh and height function)."""
    from synthetic.tunnel import side_rng

    ctx.truth["railway_bridge"] = None
    if not ctx.params.railway_bridge:
        return
    g = side_rng(ctx.rng, 5)
    ax = ctx.axes[0]
    s, m = ax.s, len(ax.xyz)
    kind = "road" if g.random() < 0.6 else "stream"
    gap = float(g.uniform(6, 11) if kind == "road" else g.uniform(3, 8))
    depth = float(g.uniform(5.0, 6.5) if kind == "road" else g.uniform(2.5, 4.0))
    skew = float(g.uniform(-0.35, 0.35))
    avoid = [s[it["vertex"]] for it in ctx.truth.get("plan", {}).values() if it["axis"] == 0]
    avoid += [t["toe_s"] + t["dirn"] * q for t in ctx.turnouts if t["main"] == 0 for q in (0, 40)]
    if ctx.tunnel is not None:
        avoid += [s[ctx.tunnel.v0], s[ctx.tunnel.v1]]
    x0, y0, x1, y1 = ctx.extent
    for _ in range(20):
        v = int(g.integers(int(0.3 * m), max(int(0.7 * m), int(0.3 * m) + 1)))
        c = ax.xyz[v, :2]
        if not (x0 + 30 < c[0] < x1 - 30 and y0 + 30 < c[1] < y1 - 30):
            continue
        if all(abs(s[v] - a) > gap + 40 for a in avoid):
            break
    else:
        return
    n = ax.normals()[v]
    d = np.array(
        [n[0] * np.cos(skew) - n[1] * np.sin(skew), n[0] * np.sin(skew) + n[1] * np.cos(skew)]
    )
    bottom = float(ax.xyz[v, 2] - depth)
    b = {
        "axis": 0,
        "vertex": v,
        "kind": kind,
        "gap": gap,
        "dir": d.tolist(),
        "centre_xy": c.tolist(),
        "bottom_z": bottom,
        "rail_z": float(ax.xyz[v, 2]),
    }
    ctx.truth["railway_bridge"] = b
    ground = ctx.ground

    def carved(xy):
        xy = np.asarray(xy, float).reshape(-1, 2)
        return np.minimum(ground(xy), _cut(b, xy))

    ctx.ground = carved
    _carve_mesh(ctx, b)
    for t in np.linspace(-25, 25, 11):  # masts, poles and trees keep out of the gap
        q = c + t * d
        ctx.keepout.append((float(q[0]), float(q[1]), gap / 2 + 3.0))


def _across(b: dict, xy: np.ndarray) -> np.ndarray:
    """Distance of points from the centre line of the road or stream under the bridge."""
    c, d = np.asarray(b["centre_xy"]), np.asarray(b["dir"])
    rel = xy - c
    return np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0])


def _cut(b: dict, xy: np.ndarray) -> np.ndarray:
    return b["bottom_z"] + np.maximum(_across(b, xy) - b["gap"] / 2, 0.0)  # 1:1 slopes


def _carve_mesh(ctx, b: dict) -> None:
    """Lower the terrain height field (the first ground part of the mesh) into the cut."""
    parts = getattr(ctx.mesh, "_parts", [])
    if not parts or int(parts[0][2][0]) != GROUND:
        return
    v = parts[0][0]
    v[:, 2] = np.minimum(v[:, 2], _cut(b, v[:, :2]))


def add(ctx) -> None:
    """Deck, parapets, abutments and the road or water surface."""
    b = ctx.truth.get("railway_bridge")
    if not b:
        return
    p, ax = ctx.params, ctx.axes[0]
    v, c, d = b["vertex"], np.asarray(b["centre_xy"]), np.asarray(b["dir"])
    lat = np.linspace(-25, 25, 201)
    t2, n2 = ax.tangents()[v], ax.normals()[v]
    near = ctx.nearest_track(ax.xyz[v, :2] + lat[:, None] * n2)[0] < 0.8
    lo, hi = float(lat[near].min()) - 2.6, float(lat[near].max()) + 2.6
    perp = np.array([-d[1], d[0]])  # across the road, roughly along the track
    cosk = max(abs(float(t2 @ perp)), 0.5)
    tank = np.sqrt(1 - cosk**2) / cosk
    half_len = (b["gap"] / 2 + 1.5) / cosk + tank * 0.5 * (hi - lo)  # covers the skewed gap
    top = b["rail_z"] - formation_depth(p)
    deck_t = float(ctx.rng.uniform(0.8, 1.2))
    t3, n3, up = np.array([*t2, 0.0]), np.array([*n2, 0.0]), np.array([0, 0, 1.0])
    fr = np.stack([t3, n3, up])
    o = ax.xyz[v, :2]
    mid = np.array([*(o + 0.5 * (lo + hi) * n2), top - deck_t / 2])
    concrete = mat("concrete")
    ctx.mesh.boxes(mid, fr, [half_len, 0.5 * (hi - lo), deck_t / 2], DECK, 0, concrete)
    ph = float(ctx.rng.uniform(1.0, 1.2))
    for e in (lo + 0.15, hi - 0.15):  # parapets along the deck edges
        q = np.array([*(o + e * n2), top + ph / 2])
        ctx.mesh.boxes(q, fr, [half_len, 0.15, ph / 2], DECK, 0, concrete)
    d3 = np.array([*d, 0.0])
    zb = b["bottom_z"] - 0.5
    reach = 0.5 * (hi - lo) / cosk + 1.5
    for sgn in (-1, 1):  # abutments at the gap edges, along the road
        q = c + sgn * (b["gap"] / 2 + 0.5) * perp + (0.5 * (lo + hi)) * d
        ctx.mesh.boxes(
            [*q, 0.5 * (zb + top - deck_t)],
            np.stack([np.array([*perp, 0.0]), d3, up]),
            [0.5, reach, 0.5 * (top - deck_t - zb)],
            ABUTMENT,
            0,
            concrete,
        )
    ts = np.linspace(-60, 60, 121)
    path = np.column_stack([c + ts[:, None] * d, np.zeros(len(ts))])
    path[:, 2] = ctx.ground(path[:, :2]) + 0.03
    wd = b["gap"] / 2 - (0.5 if b["kind"] == "road" else 0.8)
    code, material = (GROUND, "asphalt") if b["kind"] == "road" else (WATER, "asphalt")
    side = np.tile([-d[1], d[0], 0.0], (len(ts), 1))
    ctx.mesh.sweep(
        path,
        [(-wd, -0.2), (wd, -0.2), (wd, 0.0), (-wd, 0.0)],
        code,
        0,
        mat(material),
        side=side,
        up=np.tile(up, (len(ts), 1)),
    )
    b["deck_top_z"], b["deck_lateral"] = float(top), [lo, hi]
