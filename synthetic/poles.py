"""Geometry of lineside objects that are not catenary masts: signals, poles, cabinets.

Every builder adds triangles of one LAS code and one instance id to a
:class:`~synthetic.mesh.MeshBuilder` and returns the object's top height. The codes are user
codes of LAS 1.4 (64 is the catenary wire); none of them is 15 (mast), so the truth never
calls a signal post or a lamp post a mast:

- 65 :data:`POLE`: lamp posts (with a short or long arm, or none), platform lamps, telegraph
  poles, lighting poles, crossing posts
- 66 :data:`SIGNAL`: post signals (post and head), dwarf signals, speed boards, signal gantries
- 5 :data:`TRUNK` (high vegetation): bare tree trunks
- 67 :data:`CABINET`: relay cabinets (location cases) and their plinths
- 68 :data:`TROUGH`: concrete cable troughs
"""

from __future__ import annotations

import numpy as np

from synthetic.mesh import MeshBuilder, mat

POLE, SIGNAL, CABINET, TROUGH = 65, 66, 67, 68
TRUNK = 5  # high vegetation: bare tree trunks (synthetic.lookalikes)
UP = np.array([0.0, 0.0, 1.0])


def _frame(t2) -> np.ndarray:
    """Rows: the horizontal direction ``t2``, its left normal and up."""
    t = np.array([t2[0], t2[1], 0.0]) / max(float(np.hypot(t2[0], t2[1])), 1e-12)
    return np.stack([t, np.array([-t[1], t[0], 0.0]), UP])


def _box(b: MeshBuilder, c, fr, half, code, inst, material) -> None:
    b.boxes(np.asarray(c, float), fr, half, code, inst, mat(material))


def post(
    b: MeshBuilder,
    xy,
    z0: float,
    height: float,
    r: float,
    code: int,
    inst: int,
    material: str = "steel",
    taper: float = 0.8,
    sides: int = 8,
) -> float:
    """A vertical post from 0.3 m below ``z0`` to ``z0 + height``."""
    b.cylinders(
        [xy[0], xy[1], z0 - 0.3], height + 0.3, r, r * taper, code, inst, mat(material), sides
    )
    return z0 + height


def post_signal(b: MeshBuilder, xy, z0: float, t2, height: float, lamps: int, inst: int) -> float:
    """A colour-light signal: post, backplate and head with ``lamps`` aspects facing ``-t2``."""
    fr = _frame(t2)
    post(b, xy, z0, height, 0.07, SIGNAL, inst)
    hh = 0.5 * (0.25 * lamps + 0.2)  # head half height
    zc = z0 + height - hh
    c = np.array([xy[0], xy[1], zc]) - 0.12 * fr[0]
    _box(b, c, fr, [0.08, 0.17, hh], SIGNAL, inst, "steel")  # head
    _box(b, c + 0.09 * fr[0], fr, [0.01, 0.32, hh + 0.12], SIGNAL, inst, "steel")  # backplate
    return z0 + height + 0.12


def dwarf_signal(b: MeshBuilder, xy, z0: float, t2, height: float, inst: int) -> float:
    """A ground (dwarf) signal: a squat head on a concrete base."""
    fr = _frame(t2)
    _box(b, [xy[0], xy[1], z0 - 0.05], fr, [0.3, 0.3, 0.25], SIGNAL, inst, "concrete")
    _box(
        b, [xy[0], xy[1], z0 + 0.2 + height / 2], fr, [0.12, 0.2, height / 2], SIGNAL, inst, "steel"
    )
    return z0 + 0.2 + height


def speed_board(b: MeshBuilder, xy, z0: float, t2, height: float, inst: int) -> float:
    """A speed board: a slim post with a flat sign across the track direction."""
    fr = _frame(t2)
    post(b, xy, z0, height, 0.04, SIGNAL, inst, sides=6)
    c = [xy[0], xy[1], z0 + height - 0.35]
    _box(b, c, fr, [0.015, 0.3, 0.35], SIGNAL, inst, "steel")
    return z0 + height


def lamp_post(
    b: MeshBuilder, xy, z0: float, height: float, arm2, inst: int, r: float = 0.07
) -> float:
    """A lamp post whose top (luminaire included) is ``z0 + height``: post, arm, luminaire."""
    fr = _frame(arm2)
    post(b, xy, z0, height - 0.2, r, POLE, inst)
    zc = z0 + height - 0.08  # luminaire centre; its top is z0 + height
    p0, p1 = np.array([xy[0], xy[1], z0 + height - 0.25]), np.array([xy[0], xy[1], zc])
    b.tube(np.array([p0, p1 + 0.6 * fr[0]]), 0.03, POLE, inst, mat("steel"), 6)
    _box(b, p1 + 0.6 * fr[0], fr, [0.3, 0.13, 0.08], POLE, inst, "steel")
    return z0 + height


def lamp_plain(b: MeshBuilder, xy, z0: float, height: float, inst: int, r: float = 0.08) -> float:
    """A lamp post without an arm: a post-top lantern (a cone 0.5 m tall) on a plain post."""
    post(b, xy, z0, height - 0.5, r, POLE, inst)
    b.cylinders([xy[0], xy[1], z0 + height - 0.5], 0.5, 0.1, 0.25, POLE, inst, mat("steel"), 10)
    return z0 + height


def lamp_arm(
    b: MeshBuilder, xy, z0: float, height: float, arm2, reach: float, inst: int, r: float = 0.1
) -> float:
    """A lamp post whose arm reaches ``reach`` m towards ``arm2``, braced like a cantilever,
    with a luminaire at its end (the look-alike of a mast with its cantilever)."""
    fr = _frame(arm2)
    zt = z0 + height
    post(b, xy, z0, height - 0.1, r, POLE, inst, taper=0.7, sides=10)
    base = np.array([xy[0], xy[1], 0.0])
    tip = base + reach * fr[0] + [0, 0, zt - 0.05]
    b.tube(np.array([base + [0, 0, zt - 0.35], tip]), 0.04, POLE, inst, mat("steel"), 6)
    brace = np.array([base + [0, 0, zt - 1.4], base + 0.5 * reach * fr[0] + [0, 0, zt - 0.22]])
    b.tube(brace, 0.03, POLE, inst, mat("steel"), 6)
    _box(b, tip - [0, 0, 0.1], fr, [0.35, 0.15, 0.08], POLE, inst, "steel")
    return zt


def signal_gantry(b: MeshBuilder, legs, z0s, beam_z: float, t2, heads, inst: int) -> float:
    """A signal gantry: two box legs, a beam (0.6 m deep) across the tracks at ``beam_z``
    (its centre), a walkway, and a signal head hanging over each of ``heads`` facing ``-t2``."""
    fr = _frame(t2)
    for q, z0 in zip(legs, z0s, strict=True):
        _box(
            b,
            [q[0], q[1], 0.5 * (z0 - 0.3 + beam_z)],
            fr,
            [0.15, 0.15, 0.5 * (beam_z - z0 + 0.3)],
            SIGNAL,
            inst,
            "steel",
        )
    p0, p1 = (np.array([q[0], q[1], beam_z]) for q in legs)
    d = p1 - p0
    t = d / np.linalg.norm(d)
    n = np.cross([0, 0, 1.0], t)
    ax = np.stack([t, n, [0, 0, 1.0]])
    half = 0.5 * np.linalg.norm(d) + 0.2
    _box(b, 0.5 * (p0 + p1), ax, [half, 0.2, 0.3], SIGNAL, inst, "steel")
    walk = 0.5 * (p0 + p1) + [0, 0, -0.32] - 0.5 * float(np.sign(n @ fr[0]) or 1) * n
    _box(b, walk, ax, [half, 0.35, 0.02], SIGNAL, inst, "steel")
    for h in heads:
        c = np.array([h[0], h[1], beam_z - 0.9]) - 0.3 * fr[0]
        _box(b, c, fr, [0.08, 0.17, 0.55], SIGNAL, inst, "steel")
        _box(b, c + 0.09 * fr[0], fr, [0.01, 0.32, 0.65], SIGNAL, inst, "steel")
    return beam_z + 0.3


def tree_trunk(b: MeshBuilder, xy, z0: float, height: float, r: float, stubs, inst: int) -> float:
    """A bare tree trunk (no crown): a tapered wooden cylinder and a few branch stubs
    ``(azimuth, height fraction, length)``, high vegetation."""
    b.cylinders([xy[0], xy[1], z0 - 0.3], height + 0.3, r, 0.4 * r, TRUNK, inst, mat("wood"), 8)
    for az, f, ln in stubs:
        p0 = np.array([xy[0], xy[1], z0 + f * height])
        d = np.array([np.cos(az), np.sin(az), 0.8])
        b.tube(
            np.array([p0, p0 + ln * d / np.linalg.norm(d)]), 0.4 * r, TRUNK, inst, mat("wood"), 5
        )
    return z0 + height


def telegraph_pole(
    b: MeshBuilder, xy, z0: float, height: float, across2, arms: int, inst: int
) -> list[np.ndarray]:
    """A wooden pole with ``arms`` cross arms across the line; returns the wire attachments."""
    fr = _frame(across2)
    post(b, xy, z0, height, 0.13, POLE, inst, "wood", taper=0.75)
    tips = []
    for k in range(arms):
        z = z0 + height - 0.25 - 0.6 * k
        half = 0.9 - 0.15 * k
        _box(b, [xy[0], xy[1], z], fr, [half, 0.05, 0.05], POLE, inst, "wood")
        for s in (-1, 1):
            tips.append(np.array([xy[0], xy[1], z + 0.12]) + s * (half - 0.1) * fr[0])
    return tips


def lighting_pole(
    b: MeshBuilder, xy, z0: float, height: float, across2, lamps: int, inst: int
) -> float:
    """A tall tapered lighting pole with a cross arm carrying ``lamps`` floodlights."""
    fr = _frame(across2)
    post(b, xy, z0, height, 0.16, POLE, inst, taper=0.5, sides=10)
    half = 0.4 + 0.35 * lamps
    zt = z0 + height
    _box(b, [xy[0], xy[1], zt], fr, [half, 0.06, 0.06], POLE, inst, "steel")
    for x in np.linspace(-half + 0.2, half - 0.2, lamps):
        c = np.array([xy[0], xy[1], zt + 0.25]) + x * fr[0]
        _box(b, c, fr, [0.22, 0.12, 0.18], POLE, inst, "steel")
    return zt + 0.43


def cabinet(b: MeshBuilder, xy, z0: float, t2, size, inst: int) -> float:
    """A relay cabinet: a steel box (length, depth, height) on a concrete plinth."""
    fr = _frame(t2)
    ln, dp, ht = size
    _box(
        b,
        [xy[0], xy[1], z0 - 0.1],
        fr,
        [ln / 2 + 0.1, dp / 2 + 0.1, 0.25],
        CABINET,
        inst,
        "concrete",
    )
    _box(
        b, [xy[0], xy[1], z0 + 0.15 + ht / 2], fr, [ln / 2, dp / 2, ht / 2], CABINET, inst, "steel"
    )
    return z0 + 0.15 + ht


def trough(b: MeshBuilder, path: np.ndarray, side: np.ndarray, width: float, top: float) -> None:
    """A concrete cable trough along ``path`` (K, 3) at ground level, ``top`` m above it."""
    prof = [(-width / 2, -0.35), (width / 2, -0.35), (width / 2, top), (-width / 2, top)]
    k = len(path)
    b.sweep(path, prof, TROUGH, 0, mat("concrete"), side=side, up=np.tile(UP, (k, 1)))


def record(ctx, inst: int, kind: str, code: int, xy, base: float, top: float) -> None:
    """Add a pole or signal to ``truth["poles"]`` (height: top above its base)."""
    ctx.truth.setdefault("poles", []).append(
        {
            "instance": inst,
            "kind": kind,
            "code": code,
            "xy": [float(xy[0]), float(xy[1])],
            "base": float(base),
            "height": float(top - base),
        }
    )
