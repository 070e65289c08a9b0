"""Turnouts: standard geometries, crossovers and sidings for corridors, and turnout detection.

A turnout is where a diverging track leaves a main track: both axes share the toe vertex and
the diverging axis runs off to one side along a circular arc of the turnout radius up to the
crossing angle (1:n), straight beyond (:func:`offset`). :func:`find` recognises turnouts in any
set of axes (an axis end lying on another axis with nearly the same heading), so parallel
corridors with crossovers (:func:`add_corridor_turnouts`) and trip networks
(:mod:`synthetic.network`) get the same rails: :mod:`synthetic.turnout_mesh` draws switch
blades, closure rails, the common crossing (nose and wing rails) and check rails, and
:func:`track_mods` tells :mod:`synthetic.track` which plain rails and sleepers to leave out.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from synthetic.alignment import TrackAxis

#: Standard turnouts (radius m, crossing 1:n), after the German EW 60 series and EN 13232
#: turnout tables (approximate): EW 60-190-1:9 ... EW 60-1200-1:18.5.
TABLE: tuple[tuple[float, float], ...] = (
    (190.0, 9.0),
    (300.0, 9.0),
    (500.0, 12.0),
    (760.0, 14.0),
    (1200.0, 18.5),
)
FLANGEWAY = 0.045  # m, wing rail to nose (approximate)
CHECK_FLANGEWAY = 0.041  # m, check rail to running rail (approximate)
NOSE_WIDTH = 0.012  # m, width of the V where the nose starts


def offset(u: np.ndarray, radius: float, ratio: float) -> np.ndarray:
    """Lateral offset of the diverging axis ``u`` m past the toe: an arc, then straight at 1:n."""
    a = np.arctan(1.0 / ratio)
    u1, h1 = radius * np.sin(a), radius * (1 - np.cos(a))
    u = np.maximum(np.asarray(u, float), 0.0)
    arc = radius - np.sqrt(np.maximum(radius**2 - np.minimum(u, u1) ** 2, 0.0))
    return np.where(u < u1, arc, h1 + (u - u1) * np.tan(a))


def inverse(h: float, radius: float, ratio: float) -> float:
    """Distance past the toe where :func:`offset` reaches ``h``."""
    a = np.arctan(1.0 / ratio)
    h1 = radius * (1 - np.cos(a))
    if h <= h1:
        return float(np.sqrt(radius**2 - (radius - h) ** 2))
    return float(radius * np.sin(a) + (h - h1) / np.tan(a))


def crossover(u: np.ndarray, dist: float, radius: float, ratio: float) -> np.ndarray:
    """Offset 0 .. ``dist`` of a crossover made of two turnouts back to back (length 2 L/2)."""
    half = inverse(dist / 2, radius, ratio)
    u = np.clip(np.asarray(u, float), 0.0, 2 * half)
    return np.where(u <= half, offset(u, radius, ratio), dist - offset(2 * half - u, radius, ratio))


def crossover_length(dist: float, radius: float, ratio: float) -> float:
    return 2.0 * inverse(dist / 2, radius, ratio)


def draw_type(rng: np.random.Generator) -> tuple[float, float]:
    """One standard turnout from :data:`TABLE` (tight ones for sidings more often)."""
    return TABLE[int(rng.choice(len(TABLE), p=[0.15, 0.35, 0.25, 0.15, 0.10]))]


def _along(main: TrackAxis, v0: int, dirn: int, stop: float) -> np.ndarray:
    """Vertex indices from ``v0`` in direction ``dirn`` for ``stop`` m (at least 2)."""
    s = main.s
    if dirn > 0:
        v1 = int(np.searchsorted(s, s[v0] + stop))
        return np.arange(v0, min(v1, len(s) - 1) + 1)
    v1 = int(np.searchsorted(s, s[v0] - stop))
    return np.arange(v0, max(v1, 0) - 1, -1)


def _shifted(main: TrackAxis, vs: np.ndarray, lat: np.ndarray, name: str) -> TrackAxis:
    xy = main.xyz[vs, :2] + main.normals()[vs] * lat[:, None]
    return TrackAxis(np.column_stack([xy, main.xyz[vs, 2]]), main.cant[vs].copy(), name)


def add_corridor_turnouts(axes: list[TrackAxis], n: int, rng: np.random.Generator) -> list:
    """``n`` crossovers (between neighbouring tracks) or sidings (off an outer track) added
    to parallel corridor ``axes`` (left to right); returns the new axes (toe on a main axis)."""
    if n <= 0 or not axes or len(axes[0].xyz) < 200:
        return []
    new, m = [], len(axes[0].xyz)
    lat0 = [0.0] + [
        float((a.xyz[m // 2, :2] - axes[0].xyz[m // 2, :2]) @ axes[0].normals()[m // 2])
        for a in axes[1:]
    ]
    for k in range(n):
        radius, ratio = draw_type(rng)
        dirn = int(rng.choice([-1, 1]))
        if len(axes) > 1 and rng.random() < 0.6:
            i = int(rng.integers(len(axes) - 1))
            j = i + 1 if dirn > 0 else i
            a = i if dirn > 0 else i + 1  # the toe track; the crossover runs in direction dirn
            b = j if dirn > 0 else i
            dist = lat0[b] - lat0[a]
            ln = crossover_length(abs(dist), radius, ratio)
            kind = "crossover"
        else:
            a = 0 if rng.random() < 0.5 else len(axes) - 1
            side = 1.0 if a == 0 else -1.0  # sidings leave to the outside
            if len(axes) == 1:
                side = float(rng.choice([-1.0, 1.0]))
            dist = side * float(rng.uniform(4.5, 6.0))
            ln = crossover_length(abs(dist), radius, ratio) + float(rng.uniform(60, 200))
            kind = "siding"
        lo, hi = int(0.25 * m), int(0.75 * m)
        v0 = int(rng.integers(lo, hi))
        vs = _along(axes[a], v0, dirn, ln)
        if len(vs) < 20:
            continue
        u = np.abs(axes[a].s[vs] - axes[a].s[v0])
        h = crossover(u, abs(dist), radius, ratio) * np.sign(dist)
        ax = _shifted(axes[a], vs, h, f"{kind}{k}")
        if kind == "crossover" and abs(u[-1] - ln) < 1.5:
            ax.xyz[-1] = axes[b].xyz[vs[-1]]  # lands exactly on the other track
        ax.xyz[0] = axes[a].xyz[v0]
        new.append(ax)
    return new


def find(axes: list[TrackAxis], tol: float = 0.02) -> list[dict]:
    """Turnouts among ``axes``: an axis end on another axis (within ``tol`` m), same heading.

    Each: ``main``, ``div`` (axis indices), ``div_end`` (0 start, -1 end), ``v`` (toe vertex
    on main), ``dirn`` (+1: the diverging track leaves towards growing main arc length),
    ``side`` (+1: it leaves to the left of the main's normal, -1: right).
    """
    out = []
    trees = [cKDTree(a.xyz[:, :2]) for a in axes]
    for k, d in enumerate(axes):
        if len(d.xyz) < 10:
            continue
        for end in (0, -1):
            p = d.xyz[end, :2]
            inward = d.xyz[5 if end == 0 else -6, :2] - p
            inward /= max(np.linalg.norm(inward), 1e-9)
            for j, mn in enumerate(axes):
                if j == k:
                    continue
                dist, v = trees[j].query(p)
                if dist > tol:
                    continue
                t = mn.tangents()[v]
                if abs(inward @ t) < np.cos(np.radians(12)):
                    continue
                dirn = 1 if inward @ t > 0 else -1
                far = d.xyz[min(30, len(d.xyz) - 1) if end == 0 else max(-31, -len(d.xyz)), :2]
                side = 1 if (far - p) @ mn.normals()[v] > 0 else -1
                out.append(
                    {"main": j, "div": k, "div_end": end, "v": int(v), "dirn": dirn, "side": side}
                )
    return out


def profile(main: TrackAxis, div: TrackAxis, t: dict, reach: float = 150.0):
    """Distance past the toe ``u`` and lateral offset ``h`` (towards the diverging side) of the
    diverging axis' vertices, in the main's frame; and their indices on the diverging axis."""
    idx = np.arange(len(div.xyz)) if t["div_end"] == 0 else np.arange(len(div.xyz))[::-1]
    tree = cKDTree(main.xyz[:, :2])
    p = div.xyz[idx, :2]
    _, v = tree.query(p)
    rel = p - main.xyz[v, :2]
    s = main.s[v] + np.einsum("ij,ij->i", rel, main.tangents()[v])
    u = (s - main.s[t["v"]]) * t["dirn"]
    h = np.einsum("ij,ij->i", rel, main.normals()[v]) * t["side"]
    keep = (u <= reach) & (np.maximum.accumulate(u) == u)
    return u[keep], h[keep], idx[keep]


def describe(axes: list[TrackAxis], gauge: float, head: float = 0.072) -> list[dict]:
    """:func:`find` plus the geometry the mesh and the truth need (stations along the main)."""
    res = []
    for t in find(axes):
        main, div = axes[t["main"]], axes[t["div"]]
        u, h, idx = profile(main, div, t)
        h = np.maximum.accumulate(np.maximum(h, 0.0))
        if len(u) < 10 or h.max() < gauge + 2 * head + 0.05:
            continue
        sel = (h > 0.02) & (h < 0.6)
        radius = float(np.median(u[sel] ** 2 / (2 * h[sel]))) if sel.any() else float("nan")
        u_tp = float(np.interp(gauge, h, u))  # gauge lines cross: theoretical crossing point
        slope = float(np.interp(u_tp + 1, u, h) - np.interp(u_tp - 1, u, h)) / 2
        alpha = max(slope, 1e-3)

        def at(hh: float, h=h, u=u) -> float:
            return float(np.interp(hh, h, u))

        s_main = main.s[t["v"]]
        info = {
            **t,
            "radius_m": radius,
            "ratio": 1.0 / alpha,
            "angle_deg": float(np.degrees(np.arctan(alpha))),
            "u_blade": at(head),  # blade reaches full head width
            "u_heel": at(head + 0.12),
            "u_throat": at(gauge - FLANGEWAY),
            "u_tp": u_tp,
            "u_nose": at(gauge + NOSE_WIDTH),
            "u_split": at(gauge + 2 * head),
            "u_bearers": at(2.9),
            "toe_s": float(s_main),
            "toe_xy": main.xyz[t["v"], :2].tolist(),
            "frog_xy": _point(main, s_main + t["dirn"] * u_tp, t["side"] * gauge / 2).tolist(),
        }
        info["_u"], info["_h"], info["_s_div"] = u, h, div.s[idx]
        res.append(info)
    return res


def _point(ax: TrackAxis, s: float, lat: float) -> np.ndarray:
    ss = ax.s
    xy = np.array([np.interp(s, ss, ax.xyz[:, k]) for k in range(2)])
    n = np.array([np.interp(s, ss, ax.normals()[:, k]) for k in range(2)])
    return xy + lat * n / max(np.linalg.norm(n), 1e-12)


def track_mods(turnouts: list[dict], i: int) -> dict:
    """What :func:`synthetic.track.add_track` leaves out on axis ``i``.

    ``cut``: rail side ("left"/"right") -> arc-length intervals drawn by the turnout instead;
    ``skip``: sleeper intervals (the main's long bearers carry the diverging track there);
    ``extend``: (s0, s1, sign, s, h): main sleepers lengthened by h(s) towards ``sign``.
    """
    cut: dict[str, list] = {"left": [], "right": []}
    skip, extend = [], []
    for t in turnouts:
        u, h, sd = t["_u"], t["_h"], t["_s_div"]
        if t["main"] == i:
            near = "left" if t["side"] > 0 else "right"
            a, b = sorted((t["toe_s"], t["toe_s"] + t["dirn"] * t["u_split"]))
            cut[near].append((a, b))
            ub = t["u_bearers"]
            a, b = sorted((t["toe_s"] - t["dirn"] * 1.0, t["toe_s"] + t["dirn"] * ub))
            extend.append((a, b, t["side"], t["toe_s"] + t["dirn"] * u, h))
        if t["div"] == i:
            # the far rail of the diverging track (towards the main) is the curved blade
            dsign = 1 if t["div_end"] == 0 else -1  # div arc length grows away from the toe?
            far = _far_side(t, dsign)
            s_split = float(np.interp(t["u_split"], u, sd))
            s_bear = float(np.interp(t["u_bearers"], u, sd))
            cut[far].append(tuple(sorted((sd[0], s_split))))
            skip.append(tuple(sorted((sd[0], s_bear))))
    return {"cut": cut, "skip": skip, "extend": extend}


def _far_side(t: dict, dsign: int) -> str:
    """Which rail of the diverging axis (its own left/right) faces the main track."""
    # walking the diverging axis away from the toe, the main lies on the side opposite to
    # the one it leaves to; the main's sense of walking is dirn
    leaves_left = t["side"] * t["dirn"] > 0  # left in the walking direction
    left_is_far = not leaves_left
    if dsign < 0:
        left_is_far = not left_is_far
    return "left" if left_is_far else "right"


def truth(turnouts: list[dict]) -> list[dict]:
    """JSON-safe records of the turnouts (local coordinates)."""
    return [{k: v for k, v in t.items() if not k.startswith("_")} for t in turnouts]


def corridor_axes(axes: list[TrackAxis], params, rng: np.random.Generator) -> list[TrackAxis]:
    """``params.turnouts`` crossovers or sidings for a corridor whose axes have no turnout yet
    (a trip network keeps its own); drawn from a generator jumped off ``rng``."""
    from synthetic.tunnel import side_rng

    if params.turnouts <= 0 or find(axes):
        return []
    return add_corridor_turnouts(axes, int(params.turnouts), side_rng(rng, 3))
