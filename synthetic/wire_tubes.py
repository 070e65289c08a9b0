"""Wires as thin tubes for the ray caster: a prism mesh around each polyline, and the closest
approach of a ray to a wire's axis (which decides whether the beam footprint covers it)."""

from __future__ import annotations

import numpy as np

from synthetic.wire import Wire


def tube_mesh(wires: list[Wire], radius: float, sides: int = 6) -> tuple[np.ndarray, ...]:
    """Prisms around wire polylines: vertices, triangles and per-triangle code, instance,
    diameter and axis segment (T, 2, 3)."""
    verts, tris, codes, inst, diam, segs = [], [], [], [], [], []
    ang = 2 * np.pi * np.arange(sides) / sides
    base = 0
    for w in wires:
        p = np.asarray(w.points, dtype=np.float64)
        t = np.gradient(p, axis=0)
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        a = np.cross(t, [0.0, 0.0, 1.0])
        a /= np.maximum(np.linalg.norm(a, axis=1, keepdims=True), 1e-9)
        b = np.cross(t, a)
        ring = p[:, None] + radius * (
            np.cos(ang)[None, :, None] * a[:, None] + np.sin(ang)[None, :, None] * b[:, None]
        )
        verts.append(ring.reshape(-1, 3))
        i, k = np.meshgrid(np.arange(len(p) - 1), np.arange(sides), indexing="ij")
        v00, v01 = base + i * sides + k, base + i * sides + (k + 1) % sides
        v10, v11 = v00 + sides, v01 + sides
        f = np.concatenate([np.stack([v00, v10, v11], -1), np.stack([v00, v11, v01], -1)], 1)
        tris.append(f.reshape(-1, 3))
        n = len(tris[-1])
        codes.append(np.full(n, w.code, np.uint8))
        inst.append(np.full(n, w.instance, np.uint32))
        diam.append(np.full(n, w.diameter, np.float32))
        seg = np.stack([p[:-1], p[1:]], 1)
        segs.append(np.repeat(seg, 2 * sides, axis=0))
        base += len(p) * sides
    if not verts:
        empty = (np.zeros(0, d) for d in ("u1", "u4", "f4"))
        return np.zeros((0, 3)), np.zeros((0, 3), np.int32), *empty, np.zeros((0, 2, 3))
    return tuple(np.concatenate(x) for x in (verts, tris, codes, inst, diam, segs))


def closest_approach(o: np.ndarray, d: np.ndarray, seg: np.ndarray) -> tuple[np.ndarray, ...]:
    """Ray parameter of the closest approach to each segment's line, and that distance."""
    e, w0 = seg[:, 1] - seg[:, 0], o - seg[:, 0]
    b, c = np.einsum("ij,ij->i", d, e), np.einsum("ij,ij->i", e, e)
    dd, ee = np.einsum("ij,ij->i", d, w0), np.einsum("ij,ij->i", e, w0)
    den = np.maximum(c - b * b, 1e-12)
    t, u = (b * ee - c * dd) / den, (ee - b * dd) / den
    gap = w0 + t[:, None] * d - u[:, None] * e
    return t, np.linalg.norm(gap, axis=1)
