"""Permanent way: UIC60-like rails, concrete sleepers and a rough ballast bed with shoulders."""

from __future__ import annotations

import numpy as np

from synthetic.mesh import mat

RAIL, GROUND = 10, 2
# UIC60-like profile (side, up) in metres; up = 0 is the rail top, head 72 mm wide, 172 mm tall.
UIC60 = np.array(
    [(-0.030, 0.0), (0.030, 0.0), (0.036, -0.008), (0.036, -0.040), (0.014, -0.051),
     (0.0083, -0.060), (0.0083, -0.145), (0.030, -0.158), (0.075, -0.163), (0.075, -0.172),
     (-0.075, -0.172), (-0.075, -0.163), (-0.030, -0.158), (-0.0083, -0.145), (-0.0083, -0.060),
     (-0.014, -0.051), (-0.036, -0.040), (-0.036, -0.008)]
)  # fmt: skip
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
    for sgn, name in ((1.0, "left"), (-1.0, "right")):
        centre = xyz + sgn * half * side
        ctx.mesh.sweep(centre, UIC60, RAIL, 0, mat("rail"), side=side, up=up)
        ctx.rails.append({"axis": i, "side": name, "top": centre})
    # sleepers, every ~sleeper_spacing along the axis
    s = ax.s
    st = np.arange(rng.uniform(0, p.sleeper_spacing), s[-1], p.sleeper_spacing)
    if len(st):
        itp = [
            np.array([np.interp(st, s, a[:, k]) for k in range(3)]).T for a in (xyz, t, side, up)
        ]
        pos, tt, ss, uu = itp
        depth = p.rail_height + PAD + SLEEPER_H / 2
        yaw = rng.normal(0, 0.005, len(st))  # slightly skewed sleepers
        tt = tt + yaw[:, None] * ss
        ctx.mesh.boxes(
            pos - depth * uu,
            np.stack([tt, ss, uu], 1),
            np.tile([0.13, p.sleeper_length / 2, SLEEPER_H / 2], (len(st), 1)),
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
