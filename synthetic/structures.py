"""Catenary structures: H-beam, lattice and round concrete masts, portals and cantilevers."""

from __future__ import annotations

import numpy as np

from synthetic.mesh import MeshBuilder, mat

MAST, IGNORE = 15, 0


def _vbox(b: MeshBuilder, xy, t2, z0, z1, half_t, half_n, inst, off=(0.0, 0.0)) -> None:
    """A vertical box between z0 and z1, oriented along the horizontal direction ``t2``."""
    t = np.array([t2[0], t2[1], 0.0])
    n = np.array([-t2[1], t2[0], 0.0])
    c = np.array([xy[0], xy[1], 0.5 * (z0 + z1)]) + off[0] * t + off[1] * n
    b.boxes(
        c,
        np.stack([t, n, [0, 0, 1.0]]),
        [half_t, half_n, 0.5 * (z1 - z0)],
        MAST,
        inst,
        mat("steel"),
    )


def bar(b: MeshBuilder, p0, p1, r: float, code: int, inst: int, material: str) -> None:
    """A straight tube between two points."""
    b.tube(np.array([p0, p1], float), r, code, inst, mat(material), sides=6)


def mast(b: MeshBuilder, kind: str, xy, t2, z0: float, z1: float, inst: int) -> None:
    """A mast from z0 (below ground) to z1 (top), its flanges parallel to the track ``t2``."""
    if kind == "h_beam":
        for side in (-1, 1):
            _vbox(b, xy, t2, z0, z1, 0.15, 0.012, inst, off=(0.0, side * 0.13))
        _vbox(b, xy, t2, z0, z1, 0.007, 0.13, inst)
    elif kind == "concrete":
        b.cylinders([xy[0], xy[1], z0], z1 - z0, 0.22, 0.14, MAST, inst, mat("concrete"), 12)
    else:  # lattice: four corner angles plus horizontal and diagonal bracing
        t = np.array([t2[0], t2[1], 0.0])
        n = np.array([-t2[1], t2[0], 0.0])
        base = np.array([xy[0], xy[1], 0.0])
        zs = np.arange(z0, z1 + 1e-6, 0.8)
        w = np.interp(zs, [z0, z1], [0.25, 0.15])
        cs = [(1, 1), (1, -1), (-1, -1), (-1, 1)]
        corner = [base + (wt * t + wn * n)[None] * w[:, None] for wt, wn in cs]
        for c in corner:
            b.tube(c + np.outer(zs, [0, 0, 1.0]), 0.035, MAST, inst, mat("steel"), sides=4)
        for f in range(4):
            a, c = corner[f], corner[(f + 1) % 4]
            for k in range(len(zs) - 1):
                pa, pc = a[k] + [0, 0, zs[k]], c[k + 1] + [0, 0, zs[k + 1]]
                bar(b, pa, pc, 0.015, MAST, inst, "steel")
                bar(b, pa, c[k] + [0, 0, zs[k]], 0.015, MAST, inst, "steel")


def portal_beam(b: MeshBuilder, p0, p1, inst: int) -> None:
    """The cross beam of a portal between two leg tops (a box girder)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    t = d / np.linalg.norm(d)
    n = np.cross([0, 0, 1.0], t)
    n /= np.linalg.norm(n)
    b.boxes(
        0.5 * (p0 + p1),
        np.stack([t, n, np.cross(t, n)]),
        [0.5 * np.linalg.norm(d) + 0.2, 0.18, 0.25],
        MAST,
        inst,
        mat("steel"),
    )


def cantilever(b: MeshBuilder, anchor_xy, wire_xy, zc: float, zm: float) -> None:
    """Side-mast cantilever: top tube, brace tube, registration arm and steady arm (ignore)."""
    a = np.asarray(anchor_xy, float)
    w = np.asarray(wire_xy, float)
    u = (w - a) / max(np.linalg.norm(w - a), 1e-9)
    top0, top1 = [*a, zm + 0.35], [*(w + 0.2 * u), zm + 0.05]
    br0, br1 = [*a, zc - 0.25], [*(w - 0.3 * u), zm + 0.03]
    bar(b, top0, top1, 0.03, IGNORE, 0, "steel")
    bar(b, br0, br1, 0.03, IGNORE, 0, "steel")
    f = (zc + 0.3 - br0[2]) / (br1[2] - br0[2])
    e = np.asarray(br0) + f * (np.asarray(br1) - np.asarray(br0))
    g = np.array([*(w - 0.9 * u), zc + 0.2])
    bar(b, e, g, 0.018, IGNORE, 0, "steel")
    bar(b, g, [*w, zc], 0.012, IGNORE, 0, "steel")


def hanger(b: MeshBuilder, beam_z: float, wire_xy, zc: float, arm_dir) -> None:
    """Portal drop: a vertical tube from the beam past the messenger and a steady arm (ignore)."""
    w = np.asarray(wire_xy, float)
    off = w + 0.8 * np.asarray(arm_dir, float)
    bar(b, [*w, beam_z - 0.25], [*w, zc + 0.35], 0.03, IGNORE, 0, "steel")
    bar(b, [*w, zc + 0.35], [*off, zc + 0.3], 0.018, IGNORE, 0, "steel")
    bar(b, [*off, zc + 0.3], [*w, zc], 0.012, IGNORE, 0, "steel")
