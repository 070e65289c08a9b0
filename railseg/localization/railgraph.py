"""The rail graph: OSM ways split at shared nodes into edges, and the moves allowed between them.

An edge is a densified polyline between two junction nodes. A *directed edge* ``2 * e + b`` is
edge ``e`` travelled forward (``b = 0``, fraction rising) or backward (``b = 1``). At a node, a
move from one directed edge into another is allowed when the heading changes by less than
``max_turn_deg``, measured over ``tangent_m`` of each edge: geometry, not node degree, so a train
never passes from one leg of a switch to the other (docs/architecture.md, "Maps").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np


@dataclass
class Edge:
    """One edge: densified polyline (M, 2) local xy, cumulative length (M,), end nodes, tags."""

    xy: np.ndarray
    s: np.ndarray
    u: int  # OSM node id at fraction 0
    v: int  # OSM node id at fraction 1
    way_id: int
    attrs: dict[str, str] = field(default_factory=dict)

    @property
    def length(self) -> float:
        """Length of the edge (m)."""
        return float(self.s[-1])


def densify(xy: np.ndarray, step: float) -> np.ndarray:
    """The polyline with points inserted so that no segment is longer than ``step``."""
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    n = np.maximum(np.ceil(seg / step).astype(np.int64), 1)
    t = np.concatenate([np.arange(k) / k for k in n])
    i = np.repeat(np.arange(len(seg)), n)
    out = xy[i] + (xy[i + 1] - xy[i]) * t[:, None]
    return np.vstack([out, xy[-1:]])


def _clean(xy: np.ndarray, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop repeated consecutive points (zero-length segments)."""
    keep = np.r_[True, np.linalg.norm(np.diff(xy, axis=0), axis=1) > 1e-6]
    return xy[keep], ids[keep]


def split_ways(
    ways: list[tuple[int, np.ndarray, np.ndarray, dict]], switch_ids: np.ndarray, step: float
) -> list[Edge]:
    """Edges from ways ``(way_id, node_ids, xy, tags)``, split where ways share a node, at way
    ends and at switch nodes."""
    uses: dict[int, int] = {}
    for _, ids, _, _ in ways:
        for n in ids.tolist():
            uses[n] = uses.get(n, 0) + 1
        for n in (int(ids[0]), int(ids[-1])):
            uses[n] = uses.get(n, 0) + 1
    cut = {n for n, k in uses.items() if k >= 2} | set(switch_ids.tolist())
    edges = []
    for way_id, ids, xy, tags in ways:
        xy, ids = _clean(xy, ids)
        if len(ids) < 2:
            continue
        at = [0, *[i for i in range(1, len(ids) - 1) if int(ids[i]) in cut], len(ids) - 1]
        for a, b in zip(at[:-1], at[1:], strict=True):
            dense = densify(xy[a : b + 1], step)
            s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))]
            edges.append(Edge(dense, s, int(ids[a]), int(ids[b]), int(way_id), dict(tags)))
    return edges


def _point_at(e: Edge, s: float) -> np.ndarray:
    return np.array([np.interp(s, e.s, e.xy[:, 0]), np.interp(s, e.s, e.xy[:, 1])])


def end_headings(e: Edge, tangent: float) -> tuple[float, float]:
    """Heading (rad) of the forward direction at fraction 0 and at fraction 1."""
    t = min(tangent, e.length)
    d0 = _point_at(e, t) - e.xy[0]
    d1 = e.xy[-1] - _point_at(e, e.length - t)
    return float(np.arctan2(d0[1], d0[0])), float(np.arctan2(d1[1], d1[0]))


def _wrap(a: float) -> float:
    return float((a + np.pi) % (2 * np.pi) - np.pi)


@dataclass
class Moves:
    """Allowed successors per directed edge (``2 * e + b``), padded with -1."""

    succ: np.ndarray  # int64 (2E, S)
    count: np.ndarray  # int64 (2E,)
    turn: np.ndarray  # float64 (2E, S) absolute heading change (rad)
    graph: nx.DiGraph  # directed edges as nodes; arc weight = length of the target edge


def build_moves(edges: list[Edge], max_turn_deg: float, tangent: float) -> Moves:
    """The moves allowed at every node, from the heading change between edges."""
    heads = [end_headings(e, tangent) for e in edges]
    leave: dict[int, list[tuple[int, float]]] = {}  # node -> (directed edge, departure heading)
    for i, (e, (h0, h1)) in enumerate(zip(edges, heads, strict=True)):
        leave.setdefault(e.u, []).append((2 * i, h0))
        leave.setdefault(e.v, []).append((2 * i + 1, _wrap(h1 + np.pi)))
    lim = np.radians(max_turn_deg)
    lists: list[list[tuple[int, float]]] = []
    for i, (e, (h0, h1)) in enumerate(zip(edges, heads, strict=True)):
        for b, (node, arrive) in enumerate(((e.v, h1), (e.u, _wrap(h0 + np.pi)))):
            own = 2 * i + 1 - b  # the same edge travelled back
            ok = [(d, abs(_wrap(h - arrive))) for d, h in leave.get(node, []) if d != own]
            lists.append([(d, t) for d, t in ok if t < lim])
    width = max([len(x) for x in lists] + [1])
    succ = np.full((len(lists), width), -1, np.int64)
    turn = np.full((len(lists), width), np.nan)
    graph = nx.DiGraph()
    for d in range(len(lists)):
        graph.add_node(d, edge=d // 2, direction=1 - 2 * (d % 2), length=edges[d // 2].length)
    for d, items in enumerate(lists):
        for j, (t_d, t) in enumerate(sorted(items, key=lambda x: x[1])):
            succ[d, j], turn[d, j] = t_d, t
            graph.add_edge(d, t_d, weight=edges[t_d // 2].length, turn=t)
    count = np.array([len(x) for x in lists], np.int64)
    return Moves(succ, count, turn, graph)
