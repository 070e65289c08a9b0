"""Rails of a turnout: switch blades, closure rails, the common crossing and check rails.

Worked in the main track's frame: ``u`` is the distance past the toe, ``l`` the lateral
offset towards the diverging side, ``H(u)`` the diverging axis' offset, g the gauge, w the
head width. Every piece is a rail profile swept with a head interval [a(u), b(u)] (the UIC60
profile scaled to the interval), labelled rail (10):

- straight blade + closure rail + outer wing rail: the main's near rail from the toe; the
  blade's head is planed to min(H, w) beside the stock rail, the wing bends out at the throat
  to keep :data:`~synthetic.turnout.FLANGEWAY` from the nose;
- curved blade + closure rail + inner wing rail: the diverging track's rail facing the main;
- the nose (V) from the point where it is :data:`~synthetic.turnout.NOSE_WIDTH` wide until
  its legs part into two plain rails;
- check rails opposite the nose on both outer rails, raised 20 mm (approximate).

Point machine, drive rod and stretcher bars are ambiguous hardware: code 0 (ignore).
"""

from __future__ import annotations

import numpy as np

from synthetic.mesh import mat
from synthetic.track import PAD, UIC60, cant_base, track_frames
from synthetic.turnout import CHECK_FLANGEWAY, FLANGEWAY

RAIL, IGNORE = 10, 0
CHECK_W = 0.05  # check rail head width (approximate)


class _Frame:
    """The main axis' rail frames, interpolated along its arc length."""

    def __init__(self, ax, gauge: float, t: dict) -> None:
        _, self.side, self.up = track_frames(ax.xyz, ax.cant, ax.normals(), cant_base(gauge))
        self.s, self.xyz, self.t = ax.s, ax.xyz, t

    def at(self, u: np.ndarray):
        s = self.t["toe_s"] + self.t["dirn"] * np.asarray(u, float)
        f = [
            np.column_stack([np.interp(s, self.s, a[:, k]) for k in range(3)])
            for a in (self.xyz, self.side, self.up)
        ]
        return f[0], f[1] * self.t["side"], f[2]  # side now points to the diverging side


def _piece(ctx, fr: _Frame, u, a, b, dz=0.0, code=RAIL, material="rail") -> None:
    """A rail profile swept along stations ``u`` with head interval [a, b] (lateral)."""
    u, a, b = (np.asarray(x, float) for x in (u, a, b))
    if len(u) < 2:
        return
    base, side, up = fr.at(u)
    w = ctx.params.rail_head_width
    c, scale = (a + b) / 2, np.maximum(b - a, 0.004) / w
    lat = c[:, None] + UIC60[None, :, 0] * scale[:, None]
    hgt = UIC60[None, :, 1] + dz
    v = base[:, None] + lat[..., None] * side[:, None] + hgt[..., None] * up[:, None]
    k, p = v.shape[:2]
    i, j = np.meshgrid(np.arange(k - 1), np.arange(p), indexing="ij")
    a0, b0 = i * p + j, i * p + (j + 1) % p
    f = np.concatenate([np.stack([a0, b0, b0 + p], -1), np.stack([a0, b0 + p, a0 + p], -1)], 1)
    ctx.mesh.add(v.reshape(-1, 3), f.reshape(-1, 3), code, 0, mat(material))


def _stations(u0: float, u1: float, step: float = 0.2) -> np.ndarray:
    n = max(2, int(np.ceil((u1 - u0) / step)) + 1)
    return np.linspace(u0, u1, n)


def add(ctx, t: dict) -> None:
    """All parts of turnout ``t`` (a record of :func:`synthetic.turnout.describe`)."""
    p = ctx.params
    g, w = p.gauge, p.rail_head_width
    fr = _Frame(ctx.axes[t["main"]], g, t)
    uu, hh = t["_u"], t["_h"]

    def H(u):
        return np.interp(u, uu, hh)

    fw = FLANGEWAY
    u_wing = t["u_split"] + 0.3
    flare = lambda u: 0.08 * np.clip((u - (u_wing - 0.8)) / 0.8, 0, 1) ** 2  # noqa: E731
    # main's near rail: straight blade, closure rail, outer wing rail
    u = _stations(0.0, u_wing)
    h = H(u)
    thr = u >= t["u_throat"]
    a = np.where(thr, h - g / 2 + fw + flare(u), g / 2)
    b = np.where(thr, a + w, g / 2 + np.minimum(h, w))
    _piece(ctx, fr, u, a, b)
    # diverging rail facing the main: curved blade, closure rail, inner wing rail
    b = np.where(thr, g / 2 - fw - flare(u), h - g / 2)
    a = np.where(thr, b - w, b - np.minimum(h, w))
    _piece(ctx, fr, u, a, b)
    # the nose: a V from the point to where its legs part
    u = _stations(t["u_nose"], t["u_split"], 0.1)
    _piece(ctx, fr, u, np.full(len(u), g / 2), H(u) - g / 2)
    # check rails opposite the nose, on the main's far rail and the diverging near rail
    u = _stations(t["u_nose"] - 3.5, t["u_nose"] + 3.5)
    bend = 0.05 * np.clip(1 - np.minimum(u - u[0], u[-1] - u) / 1.0, 0, 1)
    a = -g / 2 + CHECK_FLANGEWAY + bend
    _piece(ctx, fr, u, a, a + CHECK_W, dz=0.02)
    b = H(u) + g / 2 - CHECK_FLANGEWAY - bend
    _piece(ctx, fr, u, b - CHECK_W, b, dz=0.02)
    _hardware(ctx, fr, t)


def _hardware(ctx, fr: _Frame, t: dict) -> None:
    """Point machine beside the toe, drive rod and two stretcher bars (ignore, code 0)."""
    p = ctx.params
    g, w = p.gauge, p.rail_head_width
    half = (g + w) / 2
    foot = -(p.rail_height + PAD)  # sleeper top
    for u0, l0, l1, dl, z0, z1 in (
        (0.6, -(half + 1.45), -(half + 0.35), 0.18, foot, foot + 0.3),  # point machine
        (0.6, -(half + 0.35), -(g / 2), 0.03, foot + 0.04, foot + 0.08),  # drive rod
        (0.6, -(g / 2), g / 2, 0.04, foot + 0.03, foot + 0.05),  # stretcher bars
        (1.4, -(g / 2), g / 2, 0.04, foot + 0.03, foot + 0.05),
    ):
        base, side, up = fr.at(np.array([u0]))
        tng = np.cross(side[0], up[0])
        c = base[0] + 0.5 * (l0 + l1) * side[0] + 0.5 * (z0 + z1) * up[0]
        ctx.mesh.boxes(
            c,
            np.stack([tng, side[0], up[0]]),
            [dl, 0.5 * (l1 - l0), 0.5 * (z1 - z0)],
            IGNORE,
            0,
            mat("steel"),
        )


def add_all(ctx) -> None:
    """Every turnout of the scene (``ctx.turnouts``)."""
    for t in ctx.turnouts:
        add(ctx, t)
