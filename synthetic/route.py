"""A route through the rail network and a speed profile; truth sensor pose at any time.

The speed profile has station stops, bounded acceleration and braking and line speeds of
60-160 km/h by default. The route walks the graph from a track end, taking at each switch one
of the moves the geometry allows, until it is long enough.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synthetic.network import Network

DT = 0.01  # s, integration step of the speed profile


@dataclass
class SpeedProfile:
    """Distance travelled ``s(t)`` sampled every ``DT`` seconds, plus the stops it makes."""

    t: np.ndarray
    s: np.ndarray
    v: np.ndarray
    stops: list[tuple[float, float, float]]  # (t_arrive, t_depart, s) of each stop

    def distance(self, t: np.ndarray | float) -> np.ndarray:
        return np.interp(t, self.t, self.s)

    def summary(self) -> dict:
        return {
            "distance_m": float(self.s[-1]),
            "v_max_kmh": float(self.v.max() * 3.6),
            "v_mean_kmh": float(self.v.mean() * 3.6),
            "stops": self.stops,
        }


def draw_speed_profile(
    rng: np.random.Generator, duration: float, v_range_kmh: tuple[float, float] = (60, 160)
) -> SpeedProfile:
    """Draw a profile at line speed: trips of 30 s or more may start at a station (40 %),
    trips over 60 s may stop at one mid-trip (60 %), the others change speed once."""
    lo, hi = (x / 3.6 for x in v_range_kmh)
    acc, brake = rng.uniform(0.3, 1.0), rng.uniform(0.5, 1.1)
    t = np.arange(0.0, duration + DT, DT)
    plan = []  # (t_from, target speed)
    start_stopped = duration >= 30 and rng.random() < 0.4
    v0 = 0.0 if start_stopped else rng.uniform(lo, hi)
    if start_stopped:
        plan.append((0.0, 0.0))
        plan.append((rng.uniform(1, 4), rng.uniform(lo, hi)))
    else:
        plan.append((0.0, v0))
    tc = rng.uniform(0.3, 0.6) * duration
    if duration > 60 and rng.random() < 0.6:  # a station stop: brake, dwell, start again
        plan.append((tc, 0.0))
        plan.append((tc + hi / brake + rng.uniform(20, 45), rng.uniform(lo, hi)))
    elif duration > 10:
        plan.append((tc, rng.uniform(lo, hi)))
    plan_t = np.array([p[0] for p in plan])
    v = np.empty_like(t)
    cur = v0
    for i, ti in enumerate(t):
        target = plan[int(np.searchsorted(plan_t, ti, side="right")) - 1][1]
        step = np.clip(target - cur, -brake * DT, acc * DT)
        cur = cur + step
        v[i] = cur
    s = np.concatenate([[0.0], np.cumsum((v[1:] + v[:-1]) / 2 * DT)])
    stops = []
    still = v < 1e-6
    edges = np.flatnonzero(np.diff(np.r_[0, still.astype(np.int8), 0]))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        stops.append((float(t[a]), float(t[b - 1]), float(s[a])))
    return SpeedProfile(t, s, v, stops)


@dataclass
class Route:
    """A polyline through the network (~1 m spacing) with the edges it follows."""

    points: np.ndarray  # (M, 3)
    edges: list[tuple[int, bool]]
    cant: np.ndarray | None = None  # (M,) left rail minus right rail, in the travel direction
    s0: float = 20.0  # route arc length where the trip starts
    gauge: float = 1.5  # cant base (m) that turns cant into roll: track.cant_base(gauge)

    def __post_init__(self) -> None:
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self.arc = np.concatenate([[0.0], np.cumsum(seg)])
        tan = np.gradient(self.points, self.arc, axis=0)
        self.tangent = tan / np.linalg.norm(tan, axis=1, keepdims=True)
        if self.cant is None:
            self.cant = np.zeros(len(self.points))

    @property
    def length(self) -> float:
        return float(self.arc[-1])

    def axis_frame(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Axis positions (K, 3) and rotations (K, 3, 3), x forward, z up, at route arc ``s``."""
        s = np.atleast_1d(np.asarray(s, dtype=np.float64)) + self.s0
        pos = np.stack([np.interp(s, self.arc, self.points[:, k]) for k in range(3)], axis=1)
        fwd = np.stack([np.interp(s, self.arc, self.tangent[:, k]) for k in range(3)], axis=1)
        fwd /= np.linalg.norm(fwd, axis=1, keepdims=True)
        flat = np.cross([0.0, 0.0, 1.0], fwd)
        flat /= np.linalg.norm(flat, axis=1, keepdims=True)
        roll = np.arcsin(np.interp(s, self.arc, self.cant) / self.gauge)[:, None]
        up0 = np.cross(fwd, flat)
        left = np.cos(roll) * flat + np.sin(roll) * up0  # cant raises the left side: roll > 0
        up = np.cross(fwd, left)
        return pos, np.stack([fwd, left, up], axis=2)


def draw_route(rng: np.random.Generator, net: Network, length: float) -> Route:
    """Walk the network from a random track end until ``length`` metres are covered."""
    ends = [(e.id, True) for e in net.edges.values() if e.u.endswith("_start")]
    ends += [(e.id, False) for e in net.edges.values() if e.v.endswith("_end")]
    edge = ends[int(rng.integers(len(ends)))]
    walk, total = [edge], net.edges[edge[0]].length
    while total < length:
        nxt = net.continuations(*walk[-1])
        if not nxt:
            break
        walk.append(nxt[int(rng.integers(len(nxt)))])
        total += net.edges[walk[-1][0]].length
    parts, cants = [], []
    for i, (eid, fwd) in enumerate(walk):
        e = net.edges[eid]
        p, c = (e.points, e.cant) if fwd else (e.points[::-1], -e.cant[::-1])
        parts.append(p if i == 0 else p[1:])
        cants.append(c if i == 0 else c[1:])
    return Route(np.concatenate(parts), walk, np.concatenate(cants))


@dataclass
class Trajectory:
    """Truth sensor pose per time: the route, the speed profile and the mounting."""

    route: Route
    speed: SpeedProfile
    height: float = 3.8  # sensor above rail top
    forward: float = 0.0  # sensor ahead of the route point (cab front)

    def poses(self, t: np.ndarray | float) -> np.ndarray:
        """Sensor-to-local poses (K, 4, 4) at times ``t``."""
        pos, rot = self.route.axis_frame(self.speed.distance(t) + self.forward)
        out = np.tile(np.eye(4), (len(pos), 1, 1))
        out[:, :3, :3] = rot
        out[:, :3, 3] = pos + rot[:, :, 2] * self.height
        return out
