"""Track alignment: straights, clothoids and circular curves; grades with vertical curves; cant.

Positions are local metric (E, N, U). Curvature is signed: positive turns left (heading grows).
``TrackAxis.cant`` is z(left rail) - z(right rail) in metres, so the outer rail of a curve is the
raised one. Parallel tracks share the stations of the group centre line (vertex i of every axis
lies on the same normal), sampled every ``ds`` metres of the centre line.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

R_MIN, R_MAX = 300.0, 3000.0
GRADE_MAX = 0.025
CANT_MAX = 0.150


@dataclass
class TrackAxis:
    """A track centre line at rail-top level, (M, 3) float64, with optional per-vertex cant."""

    xyz: np.ndarray
    cant: np.ndarray | None = None
    name: str = ""

    def __post_init__(self) -> None:
        self.xyz = np.asarray(self.xyz, dtype=np.float64)
        self.cant = np.zeros(len(self.xyz)) if self.cant is None else np.asarray(self.cant, float)

    @property
    def s(self) -> np.ndarray:
        """Cumulative 2D arc length along the axis."""
        d = np.linalg.norm(np.diff(self.xyz[:, :2], axis=0), axis=1)
        return np.concatenate([[0.0], np.cumsum(d)])

    def tangents(self) -> np.ndarray:
        """Unit horizontal tangents (M, 2)."""
        t = np.gradient(self.xyz[:, :2], axis=0)
        return t / np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)

    def normals(self) -> np.ndarray:
        """Unit horizontal left normals (M, 2)."""
        t = self.tangents()
        return np.stack([-t[:, 1], t[:, 0]], axis=1)


@dataclass
class Alignment:
    """A sampled centre line with its design elements (the truth tests check against)."""

    xyz: np.ndarray
    curvature: np.ndarray
    grade: np.ndarray
    cant: np.ndarray
    elements: list[dict] = field(default_factory=list)
    ds: float = 1.0


def _elements(rng: np.random.Generator, length: float, curve_prob: float) -> list[dict]:
    els: list[dict] = []
    s = 0.0
    while s < length:
        if els and els[-1]["type"] == "straight" and rng.random() < curve_prob:
            radius = float(np.exp(rng.uniform(np.log(R_MIN), np.log(R_MAX))))
            sign = float(rng.choice([-1.0, 1.0]))
            lc = float(rng.uniform(30.0, 100.0))
            la = float(rng.uniform(40.0, 300.0))
            for kind, ln in (("clothoid_in", lc), ("arc", la), ("clothoid_out", lc)):
                els.append({"type": kind, "s0": s, "s1": s + ln, "radius": sign * radius})
                s += ln
        else:
            ln = float(rng.uniform(30.0, 250.0))
            els.append({"type": "straight", "s0": s, "s1": s + ln, "radius": float("inf")})
            s += ln
    return els


def _curvature(els: list[dict], s: np.ndarray) -> np.ndarray:
    k = np.zeros_like(s)
    for e in els:
        m = (s >= e["s0"]) & (s < e["s1"])
        k0 = 0.0 if e["type"] == "straight" else 1.0 / e["radius"]
        u = (s[m] - e["s0"]) / (e["s1"] - e["s0"])
        k[m] = {"clothoid_in": k0 * u, "clothoid_out": k0 * (1 - u)}.get(e["type"], k0)
    return k


def _grade(rng: np.random.Generator, s: np.ndarray, max_grade: float) -> tuple[np.ndarray, list]:
    """Piecewise constant grades joined by parabolic vertical curves (linear grade change)."""
    g = np.zeros_like(s)
    pos, prev, breaks = 0.0, float(rng.uniform(-max_grade, max_grade)), []
    g[:] = prev
    while pos < s[-1]:
        pos += float(rng.uniform(150.0, 700.0))
        new = 0.0 if rng.random() < 0.25 else float(rng.uniform(-max_grade, max_grade))
        half = 0.5 * float(rng.uniform(2000.0, 10000.0)) * abs(new - prev)
        ramp = np.clip((s - (pos - half)) / max(2 * half, 1e-9), 0.0, 1.0)
        g = np.where(s >= pos - half, prev + (new - prev) * ramp, g)
        breaks.append({"s": pos, "grade_before": prev, "grade_after": new, "length": 2 * half})
        prev = new
    return g, breaks


def draw_alignment(
    rng: np.random.Generator,
    length: float,
    *,
    curve_prob: float = 0.6,
    max_grade: float = GRADE_MAX,
    ds: float = 1.0,
) -> Alignment:
    """Draw a centre line of ``length`` m starting at the origin heading east, at z = 0."""
    total = 2.0 * length + 300.0
    els = _elements(rng, total, curve_prob)
    start = float(rng.uniform(0.0, total - length))  # random phase into the element sequence
    s = np.arange(0.0, length + ds / 2, ds) + start
    k = _curvature(els, s)
    head = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * ds)])
    mid = np.concatenate([[0.0], 0.5 * (head[1:] + head[:-1])])
    xy = np.cumsum(np.stack([np.cos(mid), np.sin(mid)], 1) * ds, axis=0) - [ds, 0.0]
    g, breaks = _grade(rng, s, max_grade)
    z = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * ds)])
    speed = float(rng.uniform(80.0, 160.0))  # km/h design speed
    cant = -np.sign(k) * np.minimum(CANT_MAX, 0.7 * 11.8e-3 * speed**2 * np.abs(k))
    local = [
        {**e, "s0": e["s0"] - start, "s1": e["s1"] - start}
        for e in els
        if e["s1"] > start and e["s0"] < start + length
    ]
    for b in breaks:
        b["s"] -= start
    al = Alignment(np.column_stack([xy, z]), k, g, cant, local, ds)
    al.vertical = [b for b in breaks if 0 <= b["s"] <= length]  # type: ignore[attr-defined]
    al.speed_kmh = speed  # type: ignore[attr-defined]
    return al


def transform(xyz: np.ndarray, at: int, target: np.ndarray, heading: float) -> np.ndarray:
    """Move ``xyz`` rigidly so that vertex ``at`` lands on ``target`` with the given heading."""
    t = xyz[min(at + 1, len(xyz) - 1), :2] - xyz[max(at - 1, 0), :2]
    rot = heading - np.arctan2(t[1], t[0])
    c, s = np.cos(rot), np.sin(rot)
    xy = (xyz[:, :2] - xyz[at, :2]) @ np.array([[c, s], [-s, c]]) + target[:2]
    return np.column_stack([xy, xyz[:, 2] - xyz[at, 2] + target[2]])


def offset_axis(centre: TrackAxis, offset: float) -> TrackAxis:
    """A parallel track ``offset`` m to the left (negative: right) of ``centre``."""
    xy = centre.xyz[:, :2] + offset * centre.normals()
    return TrackAxis(np.column_stack([xy, centre.xyz[:, 2]]), centre.cant.copy())


@dataclass
class Corridor:
    """Parallel tracks (left to right) of one corridor plus the centre-line truth."""

    axes: list[TrackAxis]
    alignment: Alignment
    offsets: list[float]
    heading: float

    def truth(self) -> dict:
        al = self.alignment
        return {
            "n_tracks": len(self.axes),
            "offsets": self.offsets,
            "track_spacing": [
                float(b - a) for a, b in zip(self.offsets[1:], self.offsets[:-1], strict=False)
            ],
            "heading_rad": self.heading,
            "elements": al.elements,
            "vertical": getattr(al, "vertical", []),
            "design_speed_kmh": getattr(al, "speed_kmh", None),
            "max_abs_cant": float(np.abs(al.cant).max()),
            "max_abs_grade": float(np.abs(al.grade).max()),
        }


def draw_corridor(
    rng: np.random.Generator,
    length: float,
    *,
    centre: np.ndarray = (0.0, 0.0, 0.0),
    heading: float | None = None,
    n_tracks: int | None = None,
    spacing: tuple[float, float] = (4.0, 5.0),
    **alignment_kw,
) -> Corridor:
    """Draw 1-4 parallel tracks whose middle passes ``centre`` at ``heading`` (random if None)."""
    if n_tracks is None:
        n_tracks = int(rng.choice([1, 2, 3, 4], p=[0.35, 0.4, 0.1, 0.15]))
    heading = float(rng.uniform(-np.pi, np.pi)) if heading is None else float(heading)
    al = draw_alignment(rng, length, **alignment_kw)
    at = len(al.xyz) // 2
    al.xyz = transform(al.xyz, at, np.asarray(centre, float), heading)
    gaps = rng.uniform(*spacing, size=n_tracks - 1)
    offs = np.concatenate([[0.0], -np.cumsum(gaps)])
    offs -= offs.mean()
    mid = TrackAxis(al.xyz, al.cant)
    axes = [offset_axis(mid, float(o)) for o in offs]
    for i, a in enumerate(axes):
        a.name = f"track{i}"
    return Corridor(axes, al, [float(o) for o in offs], heading)
