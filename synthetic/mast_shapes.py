"""Shapes of the mast designs that :mod:`synthetic.mast_designs` draws (code 15, one instance).

Dimensions from practice (approximate; no one document fixes them):

- **H-beam** (rolled I-section, HEB 160-340 in EN 10365): flange width 0.16-0.30 m, depth
  0.16-0.34 m, flanges 12-20 mm, web 8-12 mm; flanges parallel to the track.
- **Lattice** (four corner angles with horizontal and diagonal bracing, as the DB
  "Winkelmast" and BR "lattice" masts): square, 0.40-0.70 m wide at the foot tapering to
  0.25-0.40 m, angles of 50-80 mm, bracing every 0.6-1.0 m. Most rays pass between the bars.
- **Round concrete** (spun, tapered; the DB "Schleuderbetonmast"): 0.38-0.45 m at the foot,
  0.26-0.32 m at the top.
- **Head-span masts** (DB "Quertragwerk", BR "headspan"): lattice, 0.6-1.0 m wide at the foot,
  their tops 3-6 m above the messenger (10-14 m above rail), carrying a sagging head-span wire
  and the upper (messengers) and lower (contact wires) cross-span wires, all other wire (13).

Mast tops, as today, are 0.5-1.0 m above the messenger (7-10 m above rail top) and stand
2.8-3.6 m from the track centre (``SceneParams.mast_offset``): within the 2.5-3.5 m of
common practice (EN 50119 leaves it to the structure gauge; DB Ril 997 uses 3.0-3.5 m).
"""

from __future__ import annotations

import numpy as np

from synthetic.mesh import MeshBuilder, mat
from synthetic.wire import Wire

MAST, OTHER_WIRE, IGNORE = 15, 13, 0


def draw_dims(design: str, rng: np.random.Generator) -> dict:
    """Per-mast dimensions (m) of a side ``design`` or of portal / head-span legs."""
    u = rng.uniform
    if design == "h_beam":
        return {"width": u(0.16, 0.30), "depth": u(0.16, 0.34), "flange": u(0.012, 0.02)}
    if design == "concrete":
        return {"foot": u(0.38, 0.45), "top": u(0.26, 0.32)}
    wide = design == "head_span"
    return {
        "foot": u(0.6, 1.0) if wide else u(0.40, 0.70),
        "top": u(0.4, 0.6) if wide else u(0.25, 0.40),
        "angle": u(0.05, 0.08),
        "panel": u(0.6, 1.0),
    }


def _frame(t2) -> tuple[np.ndarray, np.ndarray]:
    t = np.array([t2[0], t2[1], 0.0]) / max(float(np.hypot(t2[0], t2[1])), 1e-12)
    return t, np.array([-t[1], t[0], 0.0])


def h_beam(b: MeshBuilder, xy, t2, z0: float, z1: float, inst: int, d: dict) -> None:
    """Two flanges parallel to the track and the web between them."""
    t, n = _frame(t2)
    ax = np.stack([t, n, [0, 0, 1.0]])
    c = np.array([xy[0], xy[1], 0.5 * (z0 + z1)])
    hz, f = 0.5 * (z1 - z0), d["flange"]
    for side in (-1, 1):
        off = side * (0.5 * d["depth"] - 0.5 * f) * n
        b.boxes(c + off, ax, [0.5 * d["width"], 0.5 * f, hz], MAST, inst, mat("steel"))
    b.boxes(c, ax, [0.5 * f * 0.7, 0.5 * d["depth"] - f, hz], MAST, inst, mat("steel"))


def concrete(b: MeshBuilder, xy, z0: float, z1: float, inst: int, d: dict) -> None:
    """A tapered round concrete mast."""
    b.cylinders(
        [xy[0], xy[1], z0], z1 - z0, d["foot"] / 2, d["top"] / 2, MAST, inst, mat("concrete"), 16
    )


def lattice(b: MeshBuilder, xy, t2, z0: float, z1: float, inst: int, d: dict) -> None:
    """Four corner angles (L sections) with horizontals and zig-zag diagonals on each face."""
    t, n = _frame(t2)
    zs = np.linspace(z0, z1, max(int(round((z1 - z0) / d["panel"])), 2) + 1)
    half = 0.5 * np.interp(zs, [z0, z1], [d["foot"], d["top"]])
    base = np.array([xy[0], xy[1], 0.0])
    up = np.outer(zs, [0, 0, 1.0])
    signs = [(1, 1), (1, -1), (-1, -1), (-1, 1)]
    corners = [base + up + half[:, None] * (st * t + sn * n) for st, sn in signs]
    a, e = d["angle"], 0.008
    k = len(zs)
    for (st, sn), c in zip(signs, corners, strict=True):
        prof = [(0, 0), (-st * a, 0), (-st * a, -sn * e), (-st * e, -sn * e), (-st * e, -sn * a)]
        prof.append((0, -sn * a))
        b.sweep(c, prof, MAST, inst, mat("steel"), side=np.tile(t, (k, 1)), up=np.tile(n, (k, 1)))
    for f in range(4):
        p, q = corners[f], corners[(f + 1) % 4]
        for j in range(k - 1):
            lo, hi = (p, q) if j % 2 == 0 else (q, p)
            _bar(b, lo[j], hi[j + 1], 0.012, MAST, inst)
            _bar(b, p[j], q[j], 0.012, MAST, inst)


def _bar(b: MeshBuilder, p0, p1, r: float, code: int, inst: int) -> None:
    b.tube(np.array([p0, p1], float), r, code, inst, mat("steel"), sides=6)


def build(b: MeshBuilder, design: str, xy, t2, z0: float, z1: float, inst: int, d: dict):
    """One mast of ``design`` (portal and head-span legs: their ``leg`` section in ``d``)."""
    leg = d.get("leg", design)
    if leg == "h_beam":
        h_beam(b, xy, t2, z0, z1, inst, d)
    elif leg == "concrete":
        concrete(b, xy, z0, z1, inst, d)
    else:
        lattice(b, xy, t2, z0, z1, inst, d)


def _sagged(p0, p1, sag: float, step: float = 0.5) -> np.ndarray:
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    n = max(2, int(np.linalg.norm(p1[:2] - p0[:2]) / step) + 1)
    u = np.linspace(0, 1, n)[:, None]
    pts = (1 - u) * p0 + u * p1
    pts[:, 2] -= 4 * sag * (u * (1 - u))[:, 0]
    return pts


def head_span_wires(ctx, rng, xy: list, top: float, z_messenger: float, z_contact: float) -> dict:
    """The head-span wire (top to top, sagging) with droppers onto the upper cross-span wire
    (at the messengers), and the lower cross-span wire (at the contact wires): other wire."""
    (x0, y0), (x1, y1) = xy
    span = float(np.hypot(x1 - x0, y1 - y0))
    z_up, z_lo = z_messenger + 0.1, z_contact + 0.35
    sag = min(float(rng.uniform(0.08, 0.12)) * span, top - 0.3 - z_up - 0.8)
    head = _sagged([x0, y0, top - 0.3], [x1, y1, top - 0.3], max(sag, 0.0))
    d_head, d_cross = float(rng.uniform(0.014, 0.022)), float(rng.uniform(0.01, 0.014))
    ctx.wires.append(Wire(head, OTHER_WIRE, d_head, "head_span"))
    for z in (z_up, z_lo):
        ctx.wires.append(
            Wire(_sagged([x0, y0, z], [x1, y1, z], 0.0), OTHER_WIRE, d_cross, "cross_span")
        )
    for u in np.linspace(0.15, 0.85, 5):  # droppers hold the upper cross-span wire level
        k = int(round(u * (len(head) - 1)))
        p = head[k]
        if p[2] - z_up > 0.3:
            ctx.wires.append(
                Wire(np.array([p, [p[0], p[1], z_up]]), OTHER_WIRE, 0.01, "cross_span")
            )
    return {"span": span, "sag": float(max(sag, 0.0)), "upper_z": z_up, "lower_z": z_lo}


def registration(ctx, wire_xy, zc: float, z_lo: float) -> None:
    """A short registration link from the lower cross-span wire down to the contact wire."""
    w = np.asarray(wire_xy, float)
    ctx.wires.append(Wire(np.array([[*w, z_lo], [*w, zc]]), IGNORE, 0.012, "dropper"))
