"""Other wires of the overhead line: feeders on the mast tops and a high-voltage crossing."""

from __future__ import annotations

import numpy as np

from synthetic.wire import Wire

OTHER_WIRE = 13


def _sagged(p0, p1, sag: float, step: float = 1.0) -> np.ndarray:
    n = max(2, int(np.linalg.norm(np.subtract(p1, p0)[:2]) / step) + 1)
    u = np.linspace(0, 1, n)[:, None]
    pts = (1 - u) * np.asarray(p0, float) + u * np.asarray(p1, float)
    pts[:, 2] -= 4 * sag * (u * (1 - u))[:, 0]
    return pts


def feeders(ctx) -> None:
    """Feeder / return wires on the mast tops, one per side of each axis (other wire)."""
    groups: dict[tuple[int, int], list[dict]] = {}
    for m in ctx.truth["masts"]:
        ax = ctx.axes[m["axis"]]
        lat = (np.asarray(m["xy"]) - ax.xyz[m["vertex"], :2]) @ ax.normals()[m["vertex"]]
        groups.setdefault((m["axis"], int(np.sign(lat))), []).append(m)
    for ms in groups.values():
        ms.sort(key=lambda m: m["vertex"])
        for a, b in zip(ms[:-1], ms[1:], strict=False):
            span = float(np.hypot(*np.subtract(a["xy"], b["xy"])))
            if span < 2.2 * ctx.params.mast_spacing:
                sag = 0.5 * (span / 60) ** 2
                pts = _sagged([*a["xy"], a["top"] + 0.3], [*b["xy"], b["top"] + 0.3], sag)
                if ctx.tunnel is not None and ctx.tunnel.contains(pts[:, :2], 1.0).any():
                    continue  # no feeder over the tunnel roof
                ctx.wires.append(Wire(pts, OTHER_WIRE, 0.02, "feeder"))


def hv(ctx) -> None:
    """A high-voltage line crossing the corridor (3 or 6 conductors, other wire)."""
    rng, ax = ctx.rng, ctx.axes[0]
    v = int(rng.integers(len(ax.xyz) * 3 // 10, max(len(ax.xyz) * 7 // 10, 1) + 1))
    n = ax.normals()[v]
    a = float(rng.uniform(-0.6, 0.6))
    d = np.array([n[0] * np.cos(a) - n[1] * np.sin(a), n[0] * np.sin(a) + n[1] * np.cos(a)])
    e = ctx.extent
    half = 0.5 * np.hypot(e[2] - e[0], e[3] - e[1]) + 20
    perp = np.array([-d[1], d[0]])
    z0 = ax.xyz[v, 2] + float(rng.uniform(15, 25))
    levels = [0.0] if rng.random() < 0.5 else [0.0, 5.0]
    for dz in levels:
        for lat in (-4.5, 0.0, 4.5):
            c = ax.xyz[v, :2] + lat * perp
            p0, p1 = [*(c - half * d), z0 + dz + 8], [*(c + half * d), z0 + dz + 8]
            ctx.wires.append(Wire(_sagged(p0, p1, 8.0, 2.0), OTHER_WIRE, 0.03, "hv"))
    ctx.truth["hv_crossing"] = {"xy": ax.xyz[v, :2].tolist(), "z_low": float(z0)}
