"""A small rail network: two parallel main tracks, a crossover and a diverging branch.

The crossover is two standard turnouts back to back and the branch leaves through one
(radius and crossing angle from :data:`synthetic.turnout.TABLE`); the scene draws their
blades, crossings and check rails (:mod:`synthetic.turnout_mesh`).

Tracks are 3D axis polylines (E, N, U at rail-top level, local metres, ~1 m spacing). The
topology is a networkx graph whose nodes are track ends and switches; which moves a train may
make at a switch is decided from geometry (small heading change); see docs/architecture.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from synthetic import turnout
from synthetic.alignment import TrackAxis, draw_alignment, transform

#: Largest heading change (radians) a train may make when passing from one edge to the next.
MAX_TURN = np.radians(15.0)


@dataclass
class TrackEdge:
    """One edge of the rail graph: a polyline from node ``u`` to node ``v``."""

    id: int
    u: str
    v: str
    points: np.ndarray  # (M, 3) float64
    track: str
    cant: np.ndarray | None = None  # "A", "B" (main tracks), "X" (crossover), "C" (branch)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())


@dataclass
class Network:
    """Rail network: nodes (name -> xyz), edges, switch node names and whole-track axes."""

    nodes: dict[str, np.ndarray]
    edges: dict[int, TrackEdge]
    switches: list[str]
    tracks: dict[str, TrackAxis] = field(default_factory=dict)
    params: dict = field(default_factory=dict)

    def axes(self) -> list[TrackAxis]:
        """Whole-track axes (main tracks, crossover, branch) for ``build_scene``."""
        return [self.tracks[k] for k in sorted(self.tracks)]

    def graph(self) -> nx.MultiGraph:
        """Undirected multigraph; each edge carries its ``id`` and polyline."""
        g = nx.MultiGraph()
        for name, xyz in self.nodes.items():
            g.add_node(name, xyz=xyz, switch=name in self.switches)
        for e in self.edges.values():
            g.add_edge(e.u, e.v, key=e.id, id=e.id, points=e.points, track=e.track)
        return g

    def continuations(self, edge_id: int, forward: bool) -> list[tuple[int, bool]]:
        """Edges (id, forward) a train on ``edge_id`` may take next, by heading change."""
        e = self.edges[edge_id]
        node = e.v if forward else e.u
        pts = e.points if forward else e.points[::-1]
        arrive = _unit(pts[-1, :2] - pts[-4, :2])
        out = []
        for o in self.edges.values():
            if o.id == edge_id:
                continue
            for fwd, start in ((True, o.u), (False, o.v)):
                if start != node:
                    continue
                q = o.points if fwd else o.points[::-1]
                leave = _unit(q[3, :2] - q[0, :2])
                if np.arccos(np.clip(arrive @ leave, -1, 1)) < MAX_TURN:
                    out.append((o.id, fwd))
        return out


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.linalg.norm(v)), 1e-12)


def build_network(rng: np.random.Generator, length: float = 3000.0) -> Network:
    """Draw a network whose main line is ``length`` metres long (any heading, curves, grades)."""
    al = draw_alignment(rng, length, max_grade=0.015)
    centre = TrackAxis(transform(al.xyz, 0, np.zeros(3), rng.uniform(-np.pi, np.pi)), al.cant)
    n = len(centre.xyz)
    s = centre.s
    normal = centre.normals()
    d = float(rng.choice([4.0, 4.5, 4.75]))  # track centre distance

    def offset(o: np.ndarray, sel: slice = slice(None), cant: bool = False) -> TrackAxis:
        xy = centre.xyz[sel, :2] + normal[sel] * np.asarray(o)[:, None]
        return TrackAxis(np.c_[xy, centre.xyz[sel, 2]], centre.cant[sel] if cant else None)

    # crossover A -> B: two standard turnouts back to back (synthetic.turnout.TABLE); branch
    # leaving B to the right through a turnout of radius R, crossing angle 1:ratio
    xr, xn = turnout.draw_type(rng)
    lx = int(np.ceil(turnout.crossover_length(d, xr, xn)))
    sx = int(rng.uniform(0.15, 0.3) * n)
    sb = int(min(sx + lx + rng.uniform(150, 400), 0.6 * n))
    radius, ratio = turnout.draw_type(rng)
    h = turnout.offset(np.maximum(s - s[sb], 0.0), radius, ratio)
    h_max = rng.uniform(30, 60)  # the branch runs out to this lateral distance, then parallel
    h = h_max * np.tanh(h / h_max)
    a_ax = offset(np.full(n, d / 2), cant=True)
    b_ax = offset(np.full(n, -d / 2), cant=True)
    xsel = slice(sx, sx + lx + 1)
    x_ax = offset(d / 2 - turnout.crossover(s[xsel] - s[sx], d, xr, xn), xsel, cant=True)
    c_ax = offset(-d / 2 - h[sb:], slice(sb, None), cant=True)
    a_pts, b_pts, x_pts, c_pts = a_ax.xyz, b_ax.xyz, x_ax.xyz, c_ax.xyz
    x_pts[[0, -1]] = a_pts[sx], b_pts[sx + lx]  # switch points are shared exactly
    c_pts[0] = b_pts[sb]
    nodes = {
        "A_start": a_pts[0],
        "A_end": a_pts[-1],
        "B_start": b_pts[0],
        "B_end": b_pts[-1],
        "C_end": c_pts[-1],
        "SW1": a_pts[sx],
        "SW2": b_pts[sx + lx],
        "SW3": b_pts[sb],
    }
    whole = slice(None)
    pieces = [
        ("A_start", "SW1", a_ax, slice(0, sx + 1)),
        ("SW1", "A_end", a_ax, slice(sx, None)),
        ("SW1", "SW2", x_ax, whole),
        ("B_start", "SW2", b_ax, slice(0, sx + lx + 1)),
        ("SW2", "SW3", b_ax, slice(sx + lx, sb + 1)),
        ("SW3", "B_end", b_ax, slice(sb, None)),
        ("SW3", "C_end", c_ax, whole),
    ]
    edges = {}
    for i, (a, b, ax, sel) in enumerate(pieces, start=1):
        track = next(k for k, v in zip("ABCX", (a_ax, b_ax, c_ax, x_ax), strict=True) if v is ax)
        edges[i] = TrackEdge(i, a, b, ax.xyz[sel], track, ax.cant[sel])
    for name, ax in (("A", a_ax), ("B", b_ax), ("C", c_ax), ("X", x_ax)):
        ax.name = name
    tracks = {"A": a_ax, "B": b_ax, "C": c_ax, "X": x_ax}
    params = {
        "length_m": float(length),
        "track_distance_m": d,
        "crossover_s": sx,
        "crossover_length_m": lx,
        "branch_s": sb,
        "turnout_radius_m": float(radius),
        "branch_offset_max_m": float(h_max),
        "turnout_ratio": float(ratio),
        "crossover_radius_m": float(xr),
        "crossover_ratio": float(xn),
    }
    return Network(nodes, edges, ["SW1", "SW2", "SW3"], tracks, params)
