"""Trains in a trip: parked beside the route and one passing on a parallel track.

Cars are the bodies of :mod:`synthetic.trains` (code 69, one instance per train), each a rigid
body on the chord between its bogie centres. They are not part of the scene mesh: every car is
one small open3d ``RaycastingScene`` in its own frame, and each scan's rays are moved into the
frame of every car they may hit, placed at the ray's column time (:meth:`TrainCaster.at`), so
the sensor sees a passing train with its motion as it sees the own train's (motion
distortion); the nearest hit of scene and trains wins (:func:`synthetic.scan_effects.merge_solid`).

Parked trains stand on tracks the route does not use (any edge of the route is kept clear),
within ``NEAR_M`` of the part of the route the trip drives, clear of turnouts and level
crossings. A passing train runs at 80-160 km/h on the other main track, oncoming in 75 %; its
front is level with the sensor at ``t_meet_s``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

from synthetic.trains import GAP, KINDS, TRAIN, car_frames, car_mesh

MODES = ("none", "parked", "passing", "both")
NEAR_M = 40.0  # parked trains stand at most this far from the driven part of the route
PASS_KMH = (80.0, 160.0)


@dataclass
class TripTrain:
    """A train on ``axis`` whose lower-arc end is at ``a0 + w * (t - t0)`` (static: ``w = 0``)."""

    axis: int
    kind: str
    cars: int
    car_length: float
    instance: int
    a0: float
    w: float = 0.0
    t0: float = 0.0
    record: dict = field(default_factory=dict)

    @property
    def length(self) -> float:
        return self.cars * self.car_length + GAP * (self.cars - 1)

    def car_starts(self, t: np.ndarray) -> np.ndarray:
        """Arc length where each car starts (C, T) at times ``t`` (T,)."""
        a = self.a0 + self.w * (np.asarray(t, float) - self.t0)
        return a[None] + (self.car_length + GAP) * np.arange(self.cars)[:, None]


def _consist(g: np.random.Generator) -> tuple[str, int, float]:
    kind = str(g.choice(list(KINDS)))
    (l0, l1), *_ = KINDS[kind]
    return kind, int(g.integers(2, 9)), float(g.uniform(l0, l1))


def _driven(world, lookahead: float) -> np.ndarray:
    """Route points (M, 3) of the stretch the trip drives and sees ahead."""
    r = world.route
    return r.points[(r.arc >= r.s0 - 50.0) & (r.arc <= r.s0 + world.speed.s[-1] + lookahead)]


def _turnout_busy(world):
    """``i -> arc intervals of axis i`` kept clear of turnouts and level crossings."""
    from types import SimpleNamespace

    from synthetic.trains import _busy
    from synthetic.turnout import describe

    p, axes = world.scene.truth["params"], world.scene.axes
    ctx = SimpleNamespace(
        axes=axes,
        turnouts=describe(axes, p["gauge"], p["rail_head_width"]),
        truth=world.scene.truth,
    )
    return lambda i: _busy(ctx, i)


def draw_parked(
    world, g: np.random.Generator, n: int, lookahead: float, inst: int, skip: tuple[int, ...] = ()
) -> list[TripTrain]:
    """Up to ``n`` parked trains on free track (not on the route, not on axes ``skip``) within
    ``NEAR_M`` of the driven stretch of the route."""
    near_tree = cKDTree(_driven(world, lookahead)[:, :2])
    route_tree = cKDTree(world.route.points[:, :2])
    busy, spans = _turnout_busy(world), {}
    for i, ax in enumerate(world.scene.axes):
        if ax.name not in ("A", "B", "C") or i in skip:
            continue
        xy = ax.xyz[:, :2]
        ok = (route_tree.query(xy)[0] > 3.0) & (near_tree.query(xy)[0] < NEAR_M)
        spans[i] = (ax.s, np.concatenate([[0], np.cumsum(~ok)]), busy(i))
    out, used = [], {}
    for _ in range(n):
        kind, cars, ln = _consist(g)
        train = TripTrain(0, kind, cars, ln, inst + len(out), 0.0)
        total, starts = train.length, []  # (axis, arc) where the whole train fits
        for i, (s, bad_before, bad) in spans.items():
            a = s[s + total + 5.0 <= s[-1]][::5]
            i0, i1 = np.searchsorted(s, a), np.searchsorted(s, a + total, side="right")
            fits = bad_before[i1] == bad_before[i0]  # every vertex under the train is free
            for q0, q1 in bad + used.get(i, []):
                fits &= (a + total + 5 < q0) | (a - 5 > q1)
            starts += [(i, float(v)) for v in a[fits]]
        if not starts:
            break
        i, a0 = starts[int(g.integers(len(starts)))]
        used.setdefault(i, []).append((a0, a0 + total))
        train.axis, train.a0 = i, a0
        train.record = {
            "axis": world.scene.axes[i].name,
            "s0_m": a0,
            "s1_m": a0 + total,
            "kind": kind,
            "cars": cars,
            "car_length_m": ln,
            "instance": train.instance,
        }
        out.append(train)
    return out


def _clear_of_route(world, train: TripTrain, duration: float) -> bool:
    """Whether the passing train keeps 50 m from the own train wherever the route runs on its
    track during the trip (through the crossover)."""
    ax = world.scene.axes[train.axis]
    t = np.arange(0.0, duration + 0.1, 0.1)
    d, v = cKDTree(ax.xyz[:, :2]).query(world.route.axis_frame(world.speed.distance(t))[0][:, :2])
    a = train.a0 + train.w * (t - train.t0)
    s = ax.s[v]
    gap = np.abs(s - np.clip(s, a, a + train.length))
    return not np.any((d < 2.5) & (gap < 50.0))


def draw_passing(world, g: np.random.Generator, duration: float, inst: int) -> TripTrain | None:
    """A train on the other main track whose front is level with the sensor at a drawn time
    (None: the route is never beside a main track it does not use)."""
    axes = world.scene.axes
    ts = np.linspace(0.1, 0.9, 41) * duration
    pos, rot = world.route.axis_frame(world.speed.distance(ts))
    cand = []
    for i in [i for i, a in enumerate(axes) if a.name in ("A", "B")]:
        d, v = cKDTree(axes[i].xyz[:, :2]).query(pos[:, :2])
        tan = np.gradient(axes[i].xyz, axes[i].s, axis=0)[v]
        par = np.einsum("ij,ij->i", tan[:, :2], rot[:, :2, 0])
        cand += [(k, i, int(v[k]), par[k]) for k in np.flatnonzero((d > 3.0) & (d < 6.5))]
    kind, cars, ln = _consist(g)  # drawn in any case: the draws do not depend on the route
    kmh, oncoming = float(g.uniform(*PASS_KMH)), bool(g.random() < 0.75)
    first = int(g.integers(1 << 30))
    for j in range(len(cand)):
        k, i, v, par = cand[(first + j) % len(cand)]
        sgn = 1.0 if par > 0 else -1.0  # +1: the axis runs the way the route does
        w = (-sgn if oncoming else sgn) * kmh / 3.6
        train = TripTrain(i, kind, cars, ln, inst, 0.0, w, float(ts[k]))
        s_meet = float(axes[i].s[v])
        train.a0 = s_meet if w < 0 else s_meet - train.length  # the front is level at t_meet
        if not _clear_of_route(world, train, duration):
            continue
        train.record = {
            "axis": axes[i].name,
            "kind": kind,
            "cars": cars,
            "car_length_m": ln,
            "instance": inst,
            "speed_kmh": kmh,
            "oncoming": oncoming,
            "t_meet_s": train.t0,
            "meet_xy": axes[i].xyz[v, :2],
            "arc_at_meet_m": train.a0,
            "arc_rate_m_s": w,
        }
        return train
    return None


class TrainCaster:
    """Casts scan rays against the trip's trains (see the module docstring)."""

    def __init__(self, world, trains: list[TripTrain]) -> None:
        from synthetic.track import cant_base, track_frames

        self.trains, self.axes = trains, world.scene.axes
        self.gauge = float(world.scene.truth["params"]["gauge"])
        self.n_columns, self.max_range = world.lidar.n_columns, world.lidar.cfg.max_range_m
        self.scenes, self.radius, self.side = [], [], {}
        for tr in trains:
            v, f = car_mesh(tr.kind, tr.car_length)
            sc = o3d.t.geometry.RaycastingScene()
            sc.add_triangles(
                o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(f.astype(np.uint32))
            )
            self.scenes.append(sc)
            z1 = KINDS[tr.kind][2]
            self.radius.append(float(np.sqrt((tr.car_length / 2) ** 2 + 1.5**2 + (z1 / 2) ** 2)))
            ax = self.axes[tr.axis]
            base = cant_base(self.gauge)
            self.side[tr.axis] = track_frames(ax.xyz, ax.cant, ax.normals(), base)[1]

    def at(self, col_t: np.ndarray, origins: np.ndarray):
        """The ``extra`` of :meth:`synthetic.lidar_scene.LidarScene.scan` for one scan whose columns
        fire at ``col_t`` (J,) from sensor positions ``origins`` (J, 3) or (3,); None where no
        train is within range."""
        placed, o = [], np.asarray(origins, float).reshape(-1, 3)
        for tr, sc, rad in zip(self.trains, self.scenes, self.radius, strict=True):
            ax, j = self.axes[tr.axis], len(col_t)
            s0 = tr.car_starts(col_t if tr.w else col_t[:1])  # (C, J) or (C, 1): parked
            on = (s0 >= 0.0) & (s0 + tr.car_length <= ax.s[-1])
            mid, rot = car_frames(ax, s0.reshape(-1), tr.car_length, self.gauge, self.side[tr.axis])
            centre = mid + rot[:, :, 2] * (KINDS[tr.kind][2] / 2)
            mid, centre = (
                np.broadcast_to(x.reshape(*s0.shape, 3), (tr.cars, j, 3)) for x in (mid, centre)
            )
            rot = np.broadcast_to(rot.reshape(*s0.shape, 3, 3), (tr.cars, j, 3, 3))
            on = np.broadcast_to(on, (tr.cars, j))
            near = on & (np.linalg.norm(centre - o[None], axis=-1) < self.max_range + rad)
            if near.any():
                placed.append((tr, sc, rad, near, mid, rot, centre))
        if not placed:
            return None
        return lambda o, d, rays: self._hits(placed, o, d, rays)

    def _hits(self, placed, o, d, rays):
        """Nearest train hit of each ray of ``rays``: a car is cast only for the rays of the
        columns whose heading lies within its plan outline as seen from the column's origin."""
        n_col = self.n_columns
        best = np.full(len(rays), np.inf)
        inst, cos = np.zeros(len(rays), np.uint32), np.ones(len(rays))
        col = rays % n_col
        oc, hd = o[:n_col], d[:n_col, :2]  # beam 0 of each column: its origin and heading
        for tr, sc, _, near, mid, rot, centre in placed:
            half = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]]) * [tr.car_length / 2, 1.5]
            corner = mid[:, :, None, :2] + np.einsum("qa,cjba->cjqb", half, rot[..., :2, :2])
            v = centre[..., :2] - oc[None, :, :2]  # (C, J, 2) to the car's centre

            def rel(x, v=v):  # angle of x (C, J, ..., 2) from the direction to the centre
                vv = v.reshape(*v.shape[:2], *([1] * (x.ndim - 3)), 2)
                cross = vv[..., 0] * x[..., 1] - vv[..., 1] * x[..., 0]
                return np.arctan2(cross, (vv * x).sum(-1))

            ang = rel(corner - oc[None, :, None, :2])
            head = rel(np.broadcast_to(hd[None], v.shape))
            seen = near & (head > ang.min(-1) - 0.05) & (head < ang.max(-1) + 0.05)
            car, ray = np.nonzero(seen[:, col])  # candidate (car, ray) pairs
            if not len(car):
                continue
            c = col[ray]
            loc = np.einsum("cjki,cjk->cji", rot, oc[None] - mid)  # column origins, car frame
            ld = np.einsum("kji,kj->ki", rot[car, c], d[rays[ray]])
            hit = sc.cast_rays(o3d.core.Tensor(np.hstack([loc[car, c], ld]).astype(np.float32)))
            th = hit["t_hit"].numpy().astype(np.float64)
            ok = np.flatnonzero(np.isfinite(th))
            order = ok[np.argsort(th[ok], kind="stable")]
            first = order[np.unique(ray[order], return_index=True)[1]]
            first = first[th[first] < best[ray[first]]]
            best[ray[first]], inst[ray[first]] = th[first], tr.instance
            nrm = hit["primitive_normals"].numpy()[first]
            cos[ray[first]] = np.abs(np.einsum("ij,ij->i", nrm, ld[first]))
        return best, np.full(len(rays), TRAIN, np.uint8), inst, cos


def draw(
    world, g: np.random.Generator, mode: str, duration: float, lookahead: float
) -> tuple[TrainCaster, dict]:
    """The trip's trains for ``mode`` (none, parked, passing, both) and their trip.json record
    (``lookahead``: how far ahead of the last pose the scene is seen)."""
    if mode not in MODES:
        raise ValueError(f"trains must be one of {MODES} (got {mode!r})")
    m = world.scene.meshes
    inst = 1 + max([int(m.tri_instance.max(initial=0))] + [w.instance for w in world.scene.wires])
    trains, rec = [], {"mode": mode, "parked": [], "passing": []}
    if mode in ("passing", "both"):
        p = draw_passing(world, g, duration, inst)
        trains += [p] if p else []
        rec["passing"] = [p.record] if p else []
    if mode in ("parked", "both"):
        skip = tuple(t.axis for t in trains)  # parked trains keep off the passing one's track
        parked = draw_parked(world, g, 1 + int(g.random() < 0.5), lookahead, inst + 1, skip)
        trains += parked
        rec["parked"] = [t.record for t in parked]
    return TrainCaster(world, trains), rec
