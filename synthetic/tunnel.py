"""An optional tunnel: a concrete box over the tracks for some tens of metres, portal walls.

``SceneParams.tunnel`` (drawn with probability ``tunnel_prob``) asks for one on axis 0. Its
position and length come from a generator jumped off the scene generator, so the scene's own
stream of draws, and hence every scene without a tunnel, is unchanged. The box spans the group
of tracks at that place (inner walls :data:`WALL_GAP` m beyond the outer track centre lines,
ceiling above the messenger wire) and is labelled 1 (other). Masts keep out of it
(:meth:`synthetic.scene.Ctx.free`); the overhead line continues inside on hangers fixed to the
ceiling (:mod:`synthetic.ohl`). The ALS sees only the roof and the portal walls; trips treat
the tunnel as a GNSS outage zone (:func:`synthetic.gnss.zones_where`).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from synthetic.mesh import mat

UNCLASSIFIED = 1
WALL_GAP = 4.0  # inner wall face beyond the outer track centre line
WALL_T = 0.6  # wall thickness
ROOF_T = 0.8  # roof thickness
HEAD_T = 0.8  # portal wall thickness
HEAD_WING = 2.5  # portal wall beyond the tube's outer faces
HEAD_TOP = 1.2  # portal wall above the roof


def side_rng(rng: np.random.Generator, k: int) -> np.random.Generator:
    """A generator independent of ``rng`` that leaves ``rng``'s state untouched."""
    bg = rng.bit_generator
    if hasattr(bg, "jumped"):
        return np.random.Generator(bg.jumped(k))
    return np.random.default_rng([int(copy.deepcopy(rng).integers(2**62)), k])


@dataclass
class Tunnel:
    """Footprint of the tunnel along axis ``axis`` (a vertex range and lateral wall faces)."""

    axis: int
    v0: int
    v1: int
    lo: float  # lateral (along the axis normal) of the left ... right inner wall faces
    hi: float
    ceiling: float  # above rail top
    xyz: np.ndarray  # the axis vertices
    s: np.ndarray  # their arc length
    tangents: np.ndarray
    normals: np.ndarray

    def __post_init__(self) -> None:
        self._tree = cKDTree(self.xyz[:, :2])

    @classmethod
    def from_truth(cls, d: dict, axes) -> Tunnel:
        ax = axes[d["axis"]]
        return cls(
            d["axis"],
            d["v0"],
            d["v1"],
            *d["lateral"],
            d["ceiling_above_rail"],
            ax.xyz,
            ax.s,
            ax.tangents(),
            ax.normals(),
        )

    def local(self, xy) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length along the axis, lateral offset and nearest vertex of points (N, 2)."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        _, v = self._tree.query(xy)
        d = xy - self.xyz[v, :2]
        along = self.s[v] + np.einsum("ij,ij->i", d, self.tangents[v])
        return along, np.einsum("ij,ij->i", d, self.normals[v]), v

    def contains(self, xy, margin: float = 0.0, outer: bool = True) -> np.ndarray:
        """True where a point lies within the tube (outer faces, or inner with ``outer=False``)
        grown by ``margin``."""
        along, lat, _ = self.local(xy)
        t = WALL_T if outer else 0.0
        ok = (along >= self.s[self.v0] - margin) & (along <= self.s[self.v1] + margin)
        return ok & (lat >= self.lo - t - margin) & (lat <= self.hi + t + margin)

    def ceiling_z(self, xy) -> np.ndarray:
        return self.xyz[self.local(xy)[2], 2] + self.ceiling


def _lateral_span(ctx, v: int) -> tuple[float, float]:
    from synthetic.furniture import _span

    return _span(ctx, 0, v, ctx.axes[0].normals()[v], reach=25.0)


def plan(ctx) -> None:
    """Place the tunnel (if drawn) on axis 0, clear of the planned bridge and level crossing."""
    p = ctx.params
    if not p.tunnel:
        return
    g = side_rng(ctx.rng, 2)
    ax = ctx.axes[0]
    s, xy = ax.s, ax.xyz[:, :2]
    length = float(g.uniform(30.0, 80.0))
    x0, y0, x1, y1 = ctx.extent
    m = 20.0  # the tunnel centre keeps this far inside the extent
    ok = (xy[:, 0] > x0 + m) & (xy[:, 0] < x1 - m) & (xy[:, 1] > y0 + m) & (xy[:, 1] < y1 - m)
    ok &= (s > length / 2 + 5.0) & (s < s[-1] - length / 2 - 5.0)
    for item in ctx.truth.get("plan", {}).values():
        sv = s[item["vertex"]] if item["axis"] == 0 else np.inf
        ok &= np.abs(s - sv) > length / 2 + item["width"] / 2 + 20.0
    cand = np.flatnonzero(ok)
    ctx.truth["tunnel"] = None
    for _ in range(10 if len(cand) else 0):
        c = int(g.choice(cand))
        v0 = int(np.searchsorted(s, s[c] - length / 2))
        v1 = int(np.searchsorted(s, s[c] + length / 2).clip(0, len(s) - 1))
        spans = np.array([_lateral_span(ctx, v) for v in np.linspace(v0, v1, 9).astype(int)])
        if np.ptp(spans, axis=0).max() > 1.0:  # a track leaves or joins inside: try elsewhere
            continue
        lo, hi = float(spans[:, 0].min()) - WALL_GAP, float(spans[:, 1].max()) + WALL_GAP
        ceiling = p.contact_height + p.system_height + 0.6 if p.electrified else 6.0
        ctx.tunnel = Tunnel(0, v0, v1, lo, hi, ceiling, ax.xyz, s, ax.tangents(), ax.normals())
        ctx.truth["tunnel"] = {
            "axis": 0,
            "v0": v0,
            "v1": v1,
            "s0": float(s[v0]),
            "s1": float(s[v1]),
            "length": float(s[v1] - s[v0]),
            "lateral": [lo, hi],
            "ceiling_above_rail": ceiling,
            "centre_xy": ax.xyz[(v0 + v1) // 2, :2].tolist(),
            "roof_thickness": ROOF_T,
            "wall_thickness": WALL_T,
        }
        return


def add(ctx) -> None:
    """Mesh the tube (walls and roof swept along the axis) and a portal wall at each end."""
    tun = ctx.tunnel
    if tun is None:
        return
    vs = np.arange(tun.v0, tun.v1 + 1)
    path, nrm, tng = tun.xyz[vs], tun.normals[vs], tun.tangents[vs]
    a, b, h = tun.lo, tun.hi, tun.ceiling
    walls = np.concatenate([path[:, :2] + o * nrm for o in (a - WALL_T, b + WALL_T)])
    zg = ctx.ground(walls).reshape(2, -1).min(0)
    depth = path[:, 2] - np.minimum(zg, path[:, 2] - 1.0) + 0.5  # walls reach below the ground
    prof = [
        (a - WALL_T, 0),
        (a, 0),
        (a, h),
        (b, h),
        (b, 0),
        (b + WALL_T, 0),
        (b + WALL_T, h + ROOF_T),
        (a - WALL_T, h + ROOF_T),
    ]
    dz = np.zeros((len(vs), len(prof)))
    dz[:, [0, 1, 4, 5]] = -depth[:, None]
    k = len(vs)
    concrete = mat("concrete")
    ctx.mesh.sweep(
        path,
        prof,
        UNCLASSIFIED,
        0,
        concrete,
        side=np.column_stack([nrm, np.zeros(k)]),
        up=np.tile([0, 0, 1.0], (k, 1)),
        dz=dz,
    )
    top = h + ROOF_T + HEAD_TOP
    for j in (0, k - 1):
        t3, n3 = np.array([*tng[j], 0.0]), np.array([*nrm[j], 0.0])
        frame = np.stack([t3, n3, [0, 0, 1.0]])
        z0 = path[j, 2] - depth[j]
        wing = WALL_T + HEAD_WING
        pieces = [(a - wing, a, z0), (b, b + wing, z0), (a, b, path[j, 2] + h)]
        for l0, l1, zb in pieces:
            zt = path[j, 2] + top
            c = [*(path[j, :2] + 0.5 * (l0 + l1) * nrm[j]), 0.5 * (zb + zt)]
            ctx.mesh.boxes(
                c, frame, [HEAD_T / 2, 0.5 * (l1 - l0), 0.5 * (zt - zb)], UNCLASSIFIED, 0, concrete
            )
