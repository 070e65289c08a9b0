"""Look-alikes of catenary masts, drawn per trip (``--randomise``) or given: never code 15.

A pole detector trained on masts alone takes these for masts; a scene with a
:class:`Lookalikes` spec gets, beside what its :class:`~synthetic.scene.SceneParams` asks for
(shapes in :mod:`synthetic.poles`; every one its own instance, recorded in
``truth["poles"]`` with its kind, and the counts placed in ``truth["lookalikes"]``):

- ``lamp_plain`` (65): 3-8 m from a track, 4-8 m tall, a post-top lantern, no arm.
- ``lamp_arm`` (65): 2.8-4.5 m from a track (where masts stand), 6-9.5 m tall, a braced arm
  reaching to 0-1 m short of the track centre: the look-alike of a mast and its cantilever.
- ``signal_gantry`` (66): legs 2.8-3.6 m beyond the outer tracks of a group, the beam
  6.5-8 m above rail (above the messenger where electrified), a head over each track.
- ``tree_trunk`` (5): 3-9 m from a track, 4-12 m tall, 0.2-0.5 m thick, 0-3 branch stubs.
- ``platform_lamp_tall`` (65): on a platform 0.8-1.6 m in from its edge (2.4-3.3 m from the
  track centre), 6-8 m above it (catenary height), half of them with a short arm.
- ``lighting``, ``telegraph`` (65): more lighting poles, and a telegraph line where the scene
  has none (:mod:`synthetic.lineside`).
- ``bare_post`` (65): plain thin posts with nothing on top (canopy columns, sign, camera and
  fence posts), 3.5-6.5 m tall, 0.04-0.08 m in radius: in a row along the platform (every
  6-15 m, 1-3 m in from its edge, under the wires of its track) where the scene has one, else
  2.8-8 m from a track. Drawn from their own generator (``default_rng([seed, 103])``), so
  that the other look-alikes of a seed stand where they stood before the kind existed.

Sizes are approximate (typical practice). Everything is drawn from the spec's own generator:
the other objects take the same draws as without it (vegetation that would stand on an added
object is left out).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from synthetic import poles as P
from synthetic.siting import ground, roomy, spot

KINDS = (
    "lamp_plain",
    "lamp_arm",
    "signal_gantry",
    "tree_trunk",
    "platform_lamp_tall",
    "lighting",
    "telegraph",
    "bare_post",
)
ATTR = "lookalikes_spec"  # the SceneParams attribute (not a field) that carries a spec


@dataclass
class Lookalikes:
    """How many of each look-alike kind to place (telegraph: 0 or 1 line)."""

    counts: dict[str, int]
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0), repr=False)
    posts_rng: np.random.Generator = field(
        default_factory=lambda: np.random.default_rng(1), repr=False
    )
    placed: dict[str, int] = field(default_factory=dict)

    def record(self, ctx) -> None:
        got = {k: self.placed.get(k, 0) for k in KINDS}
        kinds = [q["kind"] for q in ctx.truth.get("poles", [])]
        got["lighting"] = kinds.count("lighting")  # the scene's own ones included
        got["telegraph"] = kinds.count("telegraph")
        ctx.truth["lookalikes"] = {"asked": dict(self.counts), "placed": got}


def draw(seed: int, randomise: bool = False, lookalikes=None) -> Lookalikes | None:
    """The spec of a trip of ``seed``: None unless ``randomise`` or ``lookalikes`` is given
    (``False``: none even under ``randomise``; ``True``: counts drawn; a dict: those counts,
    kinds left out 0). Everything comes from ``default_rng([seed, 102])``."""
    if lookalikes is False or (lookalikes is None and not randomise):
        return None
    rng = np.random.default_rng([int(seed), 102])
    posts = np.random.default_rng([int(seed), 103])
    if isinstance(lookalikes, dict):
        bad = set(lookalikes) - set(KINDS)
        if bad:
            raise ValueError(f"unknown look-alike kinds {sorted(bad)}; kinds: {', '.join(KINDS)}")
        return Lookalikes({k: int(lookalikes.get(k, 0)) for k in KINDS}, rng, posts)
    counts = {
        "lamp_plain": int(rng.integers(0, 6)),
        "lamp_arm": int(rng.integers(1, 6)),
        "signal_gantry": int(rng.integers(0, 3)),
        "tree_trunk": int(rng.integers(0, 9)),
        "platform_lamp_tall": int(rng.integers(0, 5)),
        "lighting": int(rng.integers(0, 4)),
        "telegraph": int(rng.random() < 0.5),
        "bare_post": int(posts.integers(0, 13)),
    }
    return Lookalikes(counts, rng, posts)


def of(ctx) -> Lookalikes | None:
    return getattr(ctx.params, ATTR, None)


def attach(params, spec: Lookalikes | None) -> None:
    """Give ``params`` the spec (no field: ``truth["params"]`` keeps its keys)."""
    if spec is not None:
        setattr(params, ATTR, spec)


def _placed(spec: Lookalikes, kind: str) -> None:
    spec.placed[kind] = spec.placed.get(kind, 0) + 1


def _near_things(ctx, xy, room: float) -> bool:
    """True if a mast or recorded pole stands within ``room`` of ``xy``."""
    pts = [m["xy"] for m in ctx.truth.get("masts", [])] + [
        q["xy"] for q in ctx.truth.get("poles", [])
    ]
    pts = np.asarray(pts, float).reshape(-1, 2)
    return bool(len(pts) and np.hypot(*(pts - xy).T).min() < room)


def _poles(ctx, spec: Lookalikes) -> None:
    rng, b = spec.rng, ctx.mesh
    for _ in range(spec.counts.get("lamp_plain", 0)):
        got = spot(ctx, (3.0, 8.0), 2.8, 0.8, rng=rng)
        if got is not None:
            xy, inst = got[0], ctx.instance()
            z0 = ground(ctx, xy)
            top = P.lamp_plain(
                b, xy, z0, float(rng.uniform(4.0, 8.0)), inst, rng.uniform(0.06, 0.1)
            )
            ctx.keepout.append((float(xy[0]), float(xy[1]), 1.0))
            P.record(ctx, inst, "lamp_plain", P.POLE, xy, z0, top)
            _placed(spec, "lamp_plain")
    for _ in range(spec.counts.get("lamp_arm", 0)):
        got = spot(ctx, (2.8, 4.5), 2.6, 1.0, rng=rng)
        if got is not None:
            xy, inst = got[0], ctx.instance()
            z0 = ground(ctx, xy)
            d, ai, vi = ctx.nearest_track(xy)
            arm = ctx.axes[int(ai[0])].xyz[int(vi[0]), :2] - xy
            reach = float(d[0] - rng.uniform(0.0, 1.0))
            h = float(rng.uniform(6.0, 9.5))
            top = P.lamp_arm(b, xy, z0, h, arm, reach, inst, rng.uniform(0.08, 0.12))
            ctx.keepout.append((float(xy[0]), float(xy[1]), 1.5))
            P.record(ctx, inst, "lamp_arm", P.POLE, xy, z0, top)
            _placed(spec, "lamp_arm")
    for _ in range(spec.counts.get("tree_trunk", 0)):
        got = spot(ctx, (3.0, 9.0), 2.8, 0.8, rng=rng)
        if got is not None:
            xy, inst = got[0], ctx.instance()
            z0 = ground(ctx, xy)
            h, r = float(rng.uniform(4.0, 12.0)), float(rng.uniform(0.1, 0.25))
            stubs = [
                (rng.uniform(0, 2 * np.pi), rng.uniform(0.4, 0.9), rng.uniform(0.5, 2.0))
                for _ in range(int(rng.integers(0, 4)))
            ]
            top = P.tree_trunk(b, xy, z0, h, r, stubs, inst)
            ctx.keepout.append((float(xy[0]), float(xy[1]), 1.0))
            P.record(ctx, inst, "tree_trunk", P.TRUNK, xy, z0, top)
            _placed(spec, "tree_trunk")


def _gantries(ctx, spec: Lookalikes) -> None:
    rng, p = spec.rng, ctx.params
    for _ in range(spec.counts.get("signal_gantry", 0)):
        for _try in range(20):
            i = int(rng.integers(len(ctx.axes)))
            ax = ctx.axes[i]
            if len(ax.xyz) < 20:
                continue
            v = int(rng.integers(5, len(ax.xyz) - 5))
            p0, n, t2 = ax.xyz[v, :2], ax.normals()[v], ax.tangents()[v]
            lat = np.arange(-25.0, 25.01, 0.25)
            d = ctx.nearest_track(p0 + lat[:, None] * n)[0]
            on = lat[d < 0.15]
            runs = np.split(on, np.flatnonzero(np.diff(on) > 1.0) + 1)
            tracks = [float(np.mean(r)) for r in runs if len(r)]
            near = [t for t in tracks if abs(t) < 14.0]
            if not near:
                continue
            off = float(rng.uniform(2.8, 3.6))
            legs = [p0 + (min(near) - off) * n, p0 + (max(near) + off) * n]
            if not all(ctx.free(q, 2.2)[0] and roomy(ctx, q, 0.5) for q in legs):
                continue
            if any(_near_things(ctx, q, 2.0) for q in legs):
                continue
            zr = float(ax.xyz[v, 2])
            over = p.contact_height + p.system_height + 0.9 if p.electrified else 0.0
            beam_z = zr + max(float(rng.uniform(6.5, 8.0)), over)
            t2 = t2 * float(rng.choice([-1.0, 1.0]))
            heads = [p0 + t * n for t in near]
            inst, z0s = ctx.instance(), [ground(ctx, q) for q in legs]
            top = P.signal_gantry(ctx.mesh, legs, z0s, beam_z, t2, heads, inst)
            for q in legs:
                ctx.keepout.append((float(q[0]), float(q[1]), 1.0))
            P.record(ctx, inst, "signal_gantry", P.SIGNAL, legs[0], z0s[0], top)
            ctx.truth["poles"][-1]["legs"] = [[float(q[0]), float(q[1])] for q in legs]
            _placed(spec, "signal_gantry")
            break


def _platform_lamps(ctx, spec: Lookalikes) -> None:
    plat, rng = ctx.truth.get("platform"), spec.rng
    if not plat:
        return
    ax = ctx.axes[plat["axis"]]
    lo, hi = sorted((plat["v0"], plat["v1"]))
    for _ in range(spec.counts.get("platform_lamp_tall", 0)):
        if hi - lo < 12:
            return
        v = int(rng.integers(lo + 5, hi - 5))
        n = ax.normals()[v]
        xy = ax.xyz[v, :2] + plat["side"] * (plat["edge"] + float(rng.uniform(0.8, 1.6))) * n
        if _near_things(ctx, xy, 1.5) or ctx.nearest_track(xy)[0][0] < plat["edge"] + 0.5:
            continue
        inst, z0 = ctx.instance(), float(ax.xyz[v, 2] + plat["height"])
        h = float(rng.uniform(6.0, 8.0))
        if rng.random() < 0.5:
            top = P.lamp_arm(ctx.mesh, xy, z0, h, -plat["side"] * n, rng.uniform(0.5, 1.5), inst)
        else:
            top = P.lamp_plain(ctx.mesh, xy, z0, h, inst)
        P.record(ctx, inst, "platform_lamp_tall", P.POLE, xy, z0, top)
        _placed(spec, "platform_lamp_tall")


def _bare_posts(ctx, spec: Lookalikes) -> None:
    rng, left = spec.posts_rng, spec.counts.get("bare_post", 0)
    plat = ctx.truth.get("platform")
    if plat and left and rng.random() < 0.7:  # a row along the platform
        ax = ctx.axes[plat["axis"]]
        lo, hi = sorted((plat["v0"], plat["v1"]))
        inward = float(rng.uniform(1.0, min(3.0, max(1.0, plat["width"] - 0.5))))
        v = lo + 3 + int(rng.integers(0, 6))
        while left and v < hi - 3:
            n = ax.normals()[v]
            xy = ax.xyz[v, :2] + plat["side"] * (plat["edge"] + inward) * n
            if not _near_things(ctx, xy, 1.0) and ctx.nearest_track(xy)[0][0] > plat["edge"]:
                z0 = float(ax.xyz[v, 2] + plat["height"])
                _bare_post(ctx, spec, xy, z0)
                left -= 1
            v += int(rng.integers(6, 16))  # the axis' vertices are about a metre apart
    for _ in range(left):
        got = spot(ctx, (2.8, 8.0), 2.6, 0.8, rng=rng)
        if got is not None:
            _bare_post(ctx, spec, got[0], ground(ctx, got[0]))


def _bare_post(ctx, spec: Lookalikes, xy, z0: float) -> None:
    rng, inst = spec.posts_rng, ctx.instance()
    h, r = float(rng.uniform(3.5, 6.5)), float(rng.uniform(0.04, 0.08))
    top = P.post(ctx.mesh, xy, z0, h, r, P.POLE, inst, taper=1.0)
    ctx.keepout.append((float(xy[0]), float(xy[1]), 0.8))
    P.record(ctx, inst, "bare_post", P.POLE, xy, z0, top)
    _placed(spec, "bare_post")


def add(ctx, spec: Lookalikes) -> None:
    """Place the spec's lamp posts, trunks, gantries, tall platform lamps and bare posts."""
    _platform_lamps(ctx, spec)
    _gantries(ctx, spec)
    _poles(ctx, spec)
    _bare_posts(ctx, spec)
