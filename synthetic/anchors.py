"""Catenary overlaps: where one tension length ends and the next begins, with anchor masts.

With chance ``SceneParams.overlap_prob`` per track, four consecutive side-mast supports
A, B, C, D become an overlap (EN 50119 style uninsulated overlap; figures approximate): over
the span B-C two contact wires run side by side :data:`SEPARATION` m apart, the one going out
of running rising to :data:`RISE` m above the running height at its end; both contact wires
are labelled contact (14) and both messengers catenary (64). Beyond the overlap each wire
leaves the track to its anchor mast (A for the new length, D for the old one): those anchor
sections, the balance-weight tensioner on the mast and the droppers are ignore (0). Each
anchor mast (code 15, it is a catenary mast) is held by a guy wire (code 13, other wire) from
its top to a ground anchor (2) behind it. Droppers and the span's sag follow the usual rule.
"""

from __future__ import annotations

import numpy as np

from synthetic import structures as st
from synthetic.mesh import mat
from synthetic.wire import Wire

CONTACT, MESSENGER, IGNORE, OTHER_WIRE, GROUND = 14, 64, 0, 13, 2
SEPARATION = 0.2  # m between the two contact wires at the supports (approximate)
RISE = 0.4  # m the out-of-running wire lies above the running one at its support


def pick(ctx, i: int, sup: list[dict]) -> int | None:
    """Index k of support B (A = k - 1 ... D = k + 2) of an overlap on axis ``i``, or None."""
    from synthetic.tunnel import side_rng

    g = side_rng(ctx.rng, 10 + i)
    if g.random() >= ctx.params.overlap_prob or len(sup) < 4:
        return None
    s = ctx.axes[i].s
    ok = []
    for k in range(1, len(sup) - 2):
        qs = sup[k - 1 : k + 3]
        spans = np.diff([s[q["v"]] for q in qs])
        side = all(not q["portal"] and q["mast"] for q in qs)
        if side and spans.max() <= 2.2 * ctx.params.mast_spacing and spans.min() >= 5:
            ok.append(k)
    return ok[int(g.integers(len(ok)))] if ok else None


def _toward_mast(q: dict) -> np.ndarray:
    d = np.asarray(q["xy"], float) - q["wire_xy"]
    return d / max(float(np.linalg.norm(d)), 1e-9)


def overlap_span(ctx, i: int, qa: dict, qb: dict, hc: float, hs: float, sag: float) -> None:
    """The two contact wires and messengers of the overlap span, with their droppers."""
    p, ax = ctx.params, ctx.axes[i]
    s, z = ax.s, ax.xyz[:, 2]
    va, vb = qa["v"], qb["v"]
    ks = np.arange(va, vb + 1)
    u = (s[ks] - s[va]) / (s[vb] - s[va])
    zr = z[ks]
    ends = {  # wire -> (xy at A, xy at B, rise profile over u)
        "old": (
            qa["wire_xy"],
            qb["wire_xy"] + SEPARATION * _toward_mast(qb),
            RISE * np.clip((u - 0.5) / 0.5, 0, 1) ** 2,
        ),
        "new": (
            qa["wire_xy"] + SEPARATION * _toward_mast(qa),
            qb["wire_xy"],
            RISE * np.clip((0.5 - u) / 0.5, 0, 1) ** 2,
        ),
    }
    for q, xy_up in ((qb, ends["old"][1]), (qa, ends["new"][0])):  # a second cantilever
        zc = float(z[q["v"]]) + hc + RISE
        arm = q["xy"] + 0.2 * (xy_up - q["xy"]) / max(float(np.linalg.norm(xy_up - q["xy"])), 1e-9)
        st.cantilever(ctx.mesh, arm, xy_up, zc, zc + hs)
    for xa, xb, rise in ends.values():
        xy = (1 - u)[:, None] * xa + u[:, None] * xb
        zc = zr + hc + rise
        zm = zc + hs - 4 * sag * u * (1 - u)
        ctx.wires.append(
            Wire(np.column_stack([xy, zc]), CONTACT, p.contact_diameter, "overlap_contact", i)
        )
        ctx.wires.append(
            Wire(np.column_stack([xy, zm]), MESSENGER, p.messenger_diameter, "overlap_messenger", i)
        )
        for ud in np.linspace(0.1, 0.9, 5):
            k = int(np.argmin(np.abs(u - ud)))
            ctx.wires.append(
                Wire(np.array([[*xy[k], zc[k]], [*xy[k], zm[k]]]), IGNORE, 0.005, "dropper")
            )


def anchors(ctx, i: int, sup: list[dict], k: int, hc: float, hs: float) -> None:
    """Anchor sections to masts A and D, tensioners, guy wires; truth of the overlap."""
    ax, z = ctx.axes[i], ctx.axes[i].xyz[:, 2]
    a, b, c, d = sup[k - 1 : k + 3]
    rec = []
    pairs = [(a, b), (d, c)]  # anchor mast, the overlap support its wire comes from
    for mast, support in pairs:
        wire_end = support["wire_xy"] + SEPARATION * _toward_mast(support)
        zr = float(z[support["v"]])
        m_xy = np.asarray(mast["xy"], float)
        away = m_xy - np.asarray(support["xy"], float)
        away /= max(float(np.linalg.norm(away)), 1e-9)
        face = m_xy + 0.25 * (np.asarray(mast["wire_xy"]) - m_xy) / max(
            float(np.linalg.norm(np.asarray(mast["wire_xy"]) - m_xy)), 1e-9
        )
        zm = float(z[mast["v"]])
        for h, code_h in ((hc, 0.3), (hc + hs, 0.3)):
            p0 = [*wire_end, zr + h + RISE]
            p1 = [*face, zm + h + code_h]
            ctx.wires.append(Wire(_line(p0, p1), IGNORE, 0.012, "anchor", i))
        top = float(mast.get("beam", zm + hc + hs + 0.7))
        zg = float(ctx.ground(m_xy[None])[0])
        foot = m_xy + away * 0.7 * (top - zg)
        zf = float(ctx.ground(foot[None])[0])
        ctx.wires.append(
            Wire(_line([*m_xy, top - 0.3], [*foot, zf + 0.2]), OTHER_WIRE, 0.02, "guy", i)
        )
        ctx.mesh.boxes([*foot, zf], np.eye(3), [0.3, 0.3, 0.25], GROUND, 0, mat("concrete"))
        w = face + 0.2 * away
        ctx.mesh.boxes([*w, zm + 2.8], np.eye(3), [0.12, 0.12, 0.6], IGNORE, 0, mat("steel"))
        rec.append({"mast": int(mast["mast"]), "xy": m_xy.tolist(), "guy_foot": foot.tolist()})
    inst = {r["mast"] for r in rec}
    for m in ctx.truth["masts"]:
        if m["instance"] in inst:
            m["anchor"] = True
    ctx.truth.setdefault("overlaps", []).append(
        {
            "axis": i,
            "vertices": [int(q["v"]) for q in (a, b, c, d)],
            "span": [float(ax.s[b["v"]]), float(ax.s[c["v"]])],
            "separation": SEPARATION,
            "rise": RISE,
            "anchors": rec,
        }
    )


def _line(p0, p1, step: float = 1.0) -> np.ndarray:
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    n = max(2, int(np.linalg.norm(p1 - p0) / step) + 1)
    u = np.linspace(0, 1, n)[:, None]
    return (1 - u) * p0 + u * p1
