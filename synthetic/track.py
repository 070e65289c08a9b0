"""Permanent way: UIC60-like rails, concrete sleepers and a rough ballast bed with shoulders."""

from __future__ import annotations

import numpy as np

from synthetic.mesh import mat
from synthetic.turnout import track_mods

RAIL, GROUND = 10, 2
# UIC60-like profile (side, up) in metres; up = 0 is the rail top, head 72 mm wide, 172 mm tall.
UIC60 = np.array(
    [
        (-0.030, 0.0),
        (0.030, 0.0),
        (0.036, -0.008),
        (0.036, -0.040),
        (0.014, -0.051),
        (0.0083, -0.060),
        (0.0083, -0.145),
        (0.030, -0.158),
        (0.075, -0.163),
        (0.075, -0.172),
        (-0.075, -0.172),
        (-0.075, -0.163),
        (-0.030, -0.158),
        (-0.0083, -0.145),
        (-0.0083, -0.060),
        (-0.014, -0.051),
        (-0.036, -0.040),
        (-0.036, -0.008),
    ]
)
PAD = 0.01  # rail pad between rail foot and sleeper
SLEEPER_H = 0.22
STANDARD_GAUGE = 1.435  # m between the inner head faces; sleepers are drawn for it, then scaled


def cant_base(gauge: float) -> float:
    """Distance over which cant is measured: 1.500 m on standard gauge, gauge + 65 mm on any."""
    return gauge + 0.065


def track_frames(xyz: np.ndarray, cant: np.ndarray, nrm2: np.ndarray, base: float = 1.5):
    """Tangent, side (rolled by cant over ``base`` m, pointing left) and up unit vectors."""
    t = np.gradient(xyz, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    roll = np.arcsin(np.clip(cant / base, -0.2, 0.2))
    side = np.column_stack([nrm2 * np.cos(roll)[:, None], np.sin(roll)])
    up = np.cross(t, side)
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    return t, side, up


def add_track(ctx, i: int) -> None:
    """Rails, sleepers and ballast for axis ``i``."""
    p, ax, rng = ctx.params, ctx.axes[i], ctx.rng
    xyz = ax.xyz
    t, side, up = track_frames(xyz, ax.cant, ax.normals(), cant_base(p.gauge))
    half = 0.5 * (p.gauge + p.rail_head_width)
    s = ax.s
    mods = track_mods(getattr(ctx, "turnouts", []), i)
    for sgn, name in ((1.0, "left"), (-1.0, "right")):
        centre = xyz + sgn * half * side
        for a, b in _kept(s, mods["cut"][name]):  # turnout rails are drawn by turnout_mesh
            c, sd, u = (_resample(s, arr, a, b) for arr in (centre, side, up))
            ctx.mesh.sweep(c, UIC60, RAIL, 0, mat("rail"), side=sd, up=u)
        ctx.rails.append({"axis": i, "side": name, "top": centre})
    # sleepers, every ~sleeper_spacing along the axis; long bearers under turnouts
    st = np.arange(rng.uniform(0, p.sleeper_spacing), s[-1], p.sleeper_spacing)
    yaw = rng.normal(0, 0.005, len(st))  # slightly skewed sleepers
    keep = np.ones(len(st), bool)
    for a, b in mods["skip"]:
        keep &= (st < a) | (st > b)
    st, yaw = st[keep], yaw[keep]
    if len(st):
        itp = [
            np.array([np.interp(st, s, a[:, k]) for k in range(3)]).T for a in (xyz, t, side, up)
        ]
        pos, tt, ss, uu = itp
        depth = p.rail_height + PAD + SLEEPER_H / 2
        tt = tt + yaw[:, None] * ss
        ext = np.zeros(len(st))
        for a, b, sign, s_at, h_at in mods["extend"]:
            o = np.argsort(s_at)
            e = np.where((st >= a) & (st <= b), np.interp(st, s_at[o], h_at[o]), 0.0)
            ext += sign * e
        ctx.mesh.boxes(
            pos - depth * uu + 0.5 * ext[:, None] * ss,
            np.stack([tt, ss, uu], 1),
            np.column_stack(
                [
                    np.full(len(st), 0.13),
                    p.sleeper_length / 2 + 0.5 * np.abs(ext),
                    np.full(len(st), SLEEPER_H / 2),
                ]
            ),
            GROUND,
            0,
            mat("concrete"),
        )
    # ballast: top slightly below the sleeper top, shoulders, slopes 1:1.5 to the formation
    top = -(p.rail_height + PAD + 0.03)
    bot = -(p.rail_height + PAD + SLEEPER_H + p.ballast_depth)
    b = p.sleeper_length / 2 + p.ballast_shoulder
    bw = b + 1.5 * (top - bot)
    lat = np.concatenate([[-bw], np.linspace(-b, b, int(2 * b / 0.2) + 1), [bw]])
    prof = np.column_stack([lat, np.where(np.abs(lat) > b + 1e-6, bot, top)])
    dz = rng.normal(0, p.ballast_roughness, (len(xyz), len(lat)))
    dz[:, [0, -1]] = 0.0
    ctx.mesh.sweep(xyz, prof, GROUND, 0, mat("ballast"), side=side, up=up, closed=False, dz=dz)
    ctx.truth.setdefault("formation_depth", float(-bot))
    ctx.truth.setdefault("ballast_half_width", float(bw))


def formation_depth(p) -> float:
    """Depth of the formation (ballast bottom) below the rail top."""
    return p.rail_height + PAD + SLEEPER_H + p.ballast_depth


def _kept(s: np.ndarray, cuts: list) -> list[tuple[float, float]]:
    """Arc-length intervals of [0, s[-1]] outside every cut interval."""
    out, a = [], 0.0
    for c0, c1 in sorted(cuts):
        if c0 > a:
            out.append((a, min(c0, s[-1])))
        a = max(a, c1)
    if a < s[-1]:
        out.append((a, float(s[-1])))
    return [(x, y) for x, y in out if y - x > 0.05]


def _resample(s: np.ndarray, arr: np.ndarray, a: float, b: float) -> np.ndarray:
    """``arr`` (per vertex) at stations a, the vertices strictly inside (a, b), and b."""
    st = np.concatenate([[a], s[(s > a + 1e-6) & (s < b - 1e-6)], [b]])
    return np.column_stack([np.interp(st, s, arr[:, k]) for k in range(arr.shape[1])])
