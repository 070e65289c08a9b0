"""GNSS receiver model: 1-10 Hz fixes with white noise, a slowly varying bias, outages under
bridges and in tunnels, and multipath near stations (where the reported std is too optimistic).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import BaseModel

from synthetic.osm import LocalFrame
from synthetic.route import Route, Trajectory


class GnssConfig(BaseModel):
    """Receiver model; ``rate_hz`` 1-10."""

    rate_hz: float = 5.0
    sigma_m: float = 0.15  # horizontal white noise (1 sigma); vertical is 1.8x
    bias_sigma_m: float = 0.4
    bias_tau_s: float = 60.0
    multipath_sigma_m: float = 2.0
    multipath_tau_s: float = 4.0
    outage_pad_m: float = 10.0  # signal lost this far before and after a structure
    reacquire_s: float = 5.0  # noise is 3x higher just after an outage
    p_dropout: float = 0.01  # random missing fixes


def draw_gnss_config(rng: np.random.Generator, **overrides) -> GnssConfig:
    """Draw a receiver: rate from {1, 2, 5, 10} Hz, noise from RTK-fixed to float quality."""
    d = {
        "rate_hz": float(rng.choice([1.0, 2.0, 5.0, 10.0])),
        "sigma_m": rng.uniform(0.02, 0.4),
        "bias_sigma_m": rng.uniform(0.05, 0.8),
        "multipath_sigma_m": rng.uniform(1.0, 4.0),
    }
    return GnssConfig(**{**{k: float(v) for k, v in d.items()}, **overrides})


def zones_along_route(route: Route, xy: np.ndarray, half_length: np.ndarray, width: float = 15.0):
    """Trip-distance intervals (s0, s1) where the route passes within ``width`` of each centre
    ``xy`` (K, 2), widened to ``half_length`` (K,) along the route."""
    out = []
    pts = route.points[:, :2]
    for c, h in zip(np.asarray(xy).reshape(-1, 2), np.atleast_1d(half_length), strict=True):
        d = np.linalg.norm(pts - c, axis=1)
        if d.min() > width + h:
            continue
        s = route.arc[int(np.argmin(d))] - route.s0
        out.append((float(s - h), float(s + h)))
    return out


def zones_where(route: Route, inside: np.ndarray):
    """Trip-distance intervals (s0, s1) of the runs of route points flagged ``inside``
    (one flag per ``route.points`` row), e.g. the stretch through a tunnel."""
    inside = np.asarray(inside, bool)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], inside.astype(np.int8), [0]])))
    arc = route.arc - route.s0
    return [
        (float(arc[a]), float(arc[b - 1])) for a, b in zip(edges[::2], edges[1::2], strict=True)
    ]


def _gauss_markov(rng: np.random.Generator, n: int, dim: int, sigma: float, a: float):
    x = np.empty((n, dim))
    x[0] = rng.normal(0, sigma, dim)
    q = sigma * np.sqrt(1 - a * a)
    for k in range(1, n):
        x[k] = a * x[k - 1] + rng.normal(0, q, dim)
    return x


def simulate_gnss(
    rng: np.random.Generator,
    traj: Trajectory,
    duration: float,
    cfg: GnssConfig,
    outages: list[tuple[float, float]] = (),
    multipath: list[tuple[float, float]] = (),
) -> np.ndarray:
    """Fixes (K, 5): t, E, N, U (local) and reported std; rows in outages are left out."""
    dt = 1.0 / cfg.rate_hz
    t = np.arange(0.0, duration + 1e-9, dt)
    n = len(t)
    truth = traj.poses(t)[:, :3, 3]
    s = traj.speed.distance(t)
    bias = _gauss_markov(rng, n, 3, cfg.bias_sigma_m, np.exp(-dt / cfg.bias_tau_s))
    mp_walk = _gauss_markov(rng, n, 3, cfg.multipath_sigma_m, np.exp(-dt / cfg.multipath_tau_s))
    white = rng.normal(0, 1, (n, 3)) * [cfg.sigma_m, cfg.sigma_m, 1.8 * cfg.sigma_m]
    out = np.zeros(n, bool)
    for a, b in outages:
        out |= (s >= a - cfg.outage_pad_m) & (s <= b + cfg.outage_pad_m)
    mp = np.zeros(n, bool)
    for a, b in multipath:
        mp |= (s >= a) & (s <= b)
    since = np.full(n, np.inf)  # seconds since the last outage sample
    last = -np.inf
    for k in range(n):
        last = t[k] if out[k] else last
        since[k] = t[k] - last
    reacq = 1.0 + 2.0 * np.clip(1 - since / cfg.reacquire_s, 0, 1)
    pos = truth + bias + white * reacq[:, None] + mp_walk * mp[:, None]
    std = np.hypot(cfg.sigma_m * reacq * np.where(mp, 1.5, 1.0), 0.5 * cfg.bias_sigma_m)
    keep = ~out & (rng.random(n) >= cfg.p_dropout)
    return np.column_stack([t, pos, std])[keep]


def without_outage(fixes: np.ndarray, start_s: float, seconds: float) -> np.ndarray:
    """``fixes`` (K, 5) less those in ``[start_s, start_s + seconds)``: a long outage (a
    tunnel, a cutting), drawn from no generator so the other fixes stay the same."""
    t = fixes[:, 0]
    return fixes[(t < start_s) | (t >= start_s + seconds)]


def write_gnss_csv(path: Path, fixes: np.ndarray, frame: LocalFrame) -> None:
    """``gnss.csv`` with columns t,lat,lon,alt,std_m (WGS84)."""
    lat, lon, alt = frame.to_wgs84(fixes[:, 1:4]) if len(fixes) else ([], [], [])
    lines = ["t,lat,lon,alt,std_m"]
    for row, la, lo, al in zip(fixes, lat, lon, alt, strict=True):
        lines.append(f"{row[0]:.3f},{la:.9f},{lo:.9f},{al:.3f},{row[4]:.3f}")
    Path(path).write_text("\n".join(lines) + "\n")
