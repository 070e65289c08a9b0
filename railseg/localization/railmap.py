"""The rail map the localization filter runs on: edges, poles, switches and vectorised queries.

A position on the map is ``(edge, frac, direction)``: an edge index, the fraction 0..1 along it,
and +1 (towards fraction 1) or -1. Built from OSM (:func:`RailMap.from_osm`) in the trip's local
frame (``frame.json``) or a configured EPSG code; see docs/architecture.md, "Maps".
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import networkx as nx
import numpy as np
from pydantic import Field
from scipy.spatial import cKDTree

from railseg.errors import InputError
from railseg.localization.frame import Frame, as_frame
from railseg.localization.osm import OsmRail, parse_gauge, read_osm
from railseg.localization.railgraph import Edge, Moves, build_moves, split_ways
from railseg.section import Section


class RailMapConfig(Section):
    railway: list[str] = Field(
        ["rail"], description="railway=* way values read (add tram, light_rail, subway)"
    )
    exclude_service: list[str] = Field(
        [], description="service=* values left out (e.g. yard, spur, siding)"
    )
    epsg: int | None = Field(None, description="EPSG code used when the trip has no frame.json")
    densify_m: float = Field(1.0, gt=0, description="longest polyline segment after densifying")
    max_turn_deg: float = Field(
        30.0, gt=0, lt=180, description="largest heading change of an allowed move at a node"
    )
    tangent_m: float = Field(
        4.0, gt=0, description="length over which an edge's end heading is measured (m)"
    )
    branch: Literal["uniform", "straight"] = Field(
        "uniform",
        description="successor at a switch: uniform at random, or the smallest heading change",
    )
    near_m: float = Field(50.0, gt=0, description="a fix farther than this from rail: no rail")


class RailMap:
    """Rail edges with their allowed moves, map poles (P, 2) and switches (S, 2), local xy."""

    def __init__(
        self,
        edges: list[Edge],
        poles: np.ndarray,
        switches: np.ndarray,
        cfg: RailMapConfig | None = None,
        frame: Frame | None = None,
        source: str = "<map>",
    ) -> None:
        self.cfg = cfg or RailMapConfig()
        self.source = source
        if not edges:
            raise InputError(source, "the map has no rail ways (railway=rail) with locations")
        self.edges = edges
        self.frame = frame
        self.poles = np.asarray(poles, np.float64).reshape(-1, 2)
        self.switches = np.asarray(switches, np.float64).reshape(-1, 2)
        self.length = np.array([e.length for e in edges])
        self.gauge = np.array([parse_gauge(e.attrs.get("gauge")) for e in edges])
        self.electrified = np.array([e.attrs.get("electrified", "no") != "no" for e in edges])
        self.moves: Moves = build_moves(edges, self.cfg.max_turn_deg, self.cfg.tangent_m)
        sizes = np.array([len(e.s) for e in edges])
        self._off = np.r_[0, np.cumsum(sizes)]
        self._base = np.r_[0.0, np.cumsum(self.length)][:-1]
        self._xy = np.vstack([e.xy for e in edges])
        self._s = np.concatenate([e.s + b for e, b in zip(edges, self._base, strict=True)])
        self._edge_of = np.repeat(np.arange(len(edges)), sizes)
        self._tree = cKDTree(self._xy)

    @property
    def graph(self) -> nx.DiGraph:
        """Directed edges ``2 * e + (direction == -1)`` as nodes, allowed moves as arcs."""
        return self.moves.graph

    @classmethod
    def from_osm(
        cls,
        path: Path | str,
        frame_or_epsg: Frame | int | str | Path,
        cfg: RailMapConfig | None = None,
    ) -> RailMap:
        """Read an OSM XML/PBF map and project it to the frame (or EPSG code)."""
        cfg = cfg or RailMapConfig()
        frame = as_frame(frame_or_epsg)
        osm = read_osm(path, tuple(cfg.railway), tuple(cfg.exclude_service))
        return cls.from_osm_data(osm, frame, cfg, str(path))

    @classmethod
    def for_trip(
        cls,
        trip_dir: Path | str,
        map_path: Path | str | None = None,
        cfg: RailMapConfig | None = None,
    ) -> RailMap:
        """The map of a trip folder (``map.osm`` unless ``map_path``) in its ``frame.json``, or
        in the configured ``epsg`` code when the trip has no frame.json."""
        cfg, trip = cfg or RailMapConfig(), Path(trip_dir)
        frame_path = trip / "frame.json"
        if frame_path.exists() or cfg.epsg is None:
            frame: Frame | int = as_frame(frame_path)
        else:
            frame = cfg.epsg
        return cls.from_osm(map_path or trip / "map.osm", frame, cfg)

    @classmethod
    def from_osm_data(
        cls, osm: OsmRail, frame: Frame, cfg: RailMapConfig | None = None, source: str = "<map>"
    ) -> RailMap:
        """A RailMap from already-read OSM content."""
        cfg = cfg or RailMapConfig()
        ways = [
            (w.way_id, w.node_ids, frame.to_local(w.lonlat[:, 0], w.lonlat[:, 1]), w.tags)
            for w in osm.ways
        ]
        edges = split_ways(ways, osm.switch_ids, cfg.densify_m)
        poles = frame.to_local(osm.mast_lonlat[:, 0], osm.mast_lonlat[:, 1])
        switches = frame.to_local(osm.switch_lonlat[:, 0], osm.switch_lonlat[:, 1])
        return cls(edges, poles, switches, cfg, frame, source)

    # -- positions -------------------------------------------------------------------------
    def _seg(self, edge: np.ndarray, frac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        gs = self._base[edge] + np.clip(frac, 0.0, 1.0) * self.length[edge]
        i = np.searchsorted(self._s, gs, side="right") - 1
        i = np.clip(i, self._off[edge], self._off[edge + 1] - 2)
        return i, gs

    def pose(
        self, edge: np.ndarray, frac: np.ndarray, direction: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Position (K, 2) and heading (K,) rad at ``(edge, frac)``; the heading is the edge's
        forward one, turned by pi where ``direction`` is -1."""
        edge = np.asarray(edge, np.int64).reshape(-1)
        frac = np.broadcast_to(np.asarray(frac, np.float64), edge.shape)
        i, gs = self._seg(edge, frac)
        a, b = self._xy[i], self._xy[i + 1]
        ds = self._s[i + 1] - self._s[i]
        t = np.clip((gs - self._s[i]) / np.where(ds > 0, ds, 1.0), 0.0, 1.0)
        xy = a + (b - a) * t[:, None]
        heading = np.arctan2(b[:, 1] - a[:, 1], b[:, 0] - a[:, 0])
        if direction is not None:
            heading = np.where(np.asarray(direction) < 0, heading + np.pi, heading)
            heading = (heading + np.pi) % (2 * np.pi) - np.pi
        return xy, heading

    def move(
        self,
        edge: np.ndarray,
        frac: np.ndarray,
        direction: np.ndarray,
        distance: np.ndarray,
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Move K positions ``distance`` metres along their direction (backwards where
        negative), through switches onto a successor drawn with ``rng`` (uniformly, or the
        straightest with ``branch: straight``); a position stops at a dead end."""
        edge = np.array(edge, np.int64).reshape(-1)
        k = len(edge)
        frac = np.array(np.broadcast_to(np.asarray(frac, np.float64), (k,)))
        dirn = np.array(np.broadcast_to(np.asarray(direction, np.int64), (k,)))
        dist = np.broadcast_to(np.asarray(distance, np.float64), (k,))
        back = dist < 0
        dirn[back] *= -1
        left = np.abs(dist).copy()
        s = frac * self.length[edge]
        active = left > 0
        for _ in range(100_000):
            if not active.any():
                break
            idx = np.flatnonzero(active)
            e, d = edge[idx], dirn[idx]
            room = np.where(d > 0, self.length[e] - s[idx], s[idx])
            fits = left[idx] <= room
            f = idx[fits]
            s[f] += dirn[f] * left[f]
            active[f] = False
            out = idx[~fits]
            if not len(out):
                break
            left[out] -= room[~fits]
            code = 2 * edge[out] + (dirn[out] < 0)
            n = self.moves.count[code]
            dead = n == 0
            stop = out[dead]
            s[stop] = np.where(dirn[stop] > 0, self.length[edge[stop]], 0.0)
            active[stop] = False
            go, code, n = out[~dead], code[~dead], n[~dead]
            if not len(go):
                continue
            if self.cfg.branch == "uniform":
                pick = np.minimum((rng.random(len(go)) * n).astype(np.int64), n - 1)
            else:
                pick = np.zeros(len(go), np.int64)  # successors are sorted by heading change
            nxt = self.moves.succ[code, pick]
            edge[go], dirn[go] = nxt // 2, 1 - 2 * (nxt % 2)
            s[go] = np.where(dirn[go] > 0, 0.0, self.length[edge[go]])
        dirn[back] *= -1
        return edge, np.clip(s / self.length[edge], 0.0, 1.0), dirn

    def at_dead_end(self, edge: np.ndarray, frac: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """True where a position sits at the end of its edge with no move onward."""
        edge = np.asarray(edge, np.int64).reshape(-1)
        d = np.broadcast_to(np.asarray(direction), edge.shape)
        f = np.broadcast_to(np.asarray(frac, np.float64), edge.shape)
        at_end = np.where(d > 0, f >= 1.0 - 1e-12, f <= 1e-12)
        return at_end & (self.moves.count[2 * edge + (d < 0)] == 0)

    # -- queries ---------------------------------------------------------------------------
    def nearest(
        self,
        xy: np.ndarray,
        k: int = 4,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Nearest rail point to each of K points: (edge, frac, distance, forward heading)."""
        xy = np.asarray(xy, np.float64).reshape(-1, 2)
        k = min(k, len(self._xy))
        _, nb = self._tree.query(xy, k=k)
        nb = np.asarray(nb).reshape(len(xy), k)
        a = np.concatenate([nb - 1, nb], axis=1)  # segment (a, a + 1) before and after each
        a = np.clip(a, 0, len(self._xy) - 2)
        same = self._edge_of[a] == self._edge_of[a + 1]
        p, q = self._xy[a], self._xy[a + 1]
        v = q - p
        vv = np.einsum("kjc,kjc->kj", v, v)
        t = np.clip(np.einsum("kjc,kjc->kj", xy[:, None] - p, v) / np.maximum(vv, 1e-12), 0, 1)
        foot = p + v * t[..., None]
        d = np.where(same, np.linalg.norm(foot - xy[:, None], axis=2), np.inf)
        j = np.argmin(d, axis=1)
        r = np.arange(len(xy))
        seg = a[r, j]
        edge = self._edge_of[seg]
        gs = self._s[seg] + t[r, j] * (self._s[seg + 1] - self._s[seg])
        frac = np.clip((gs - self._base[edge]) / self.length[edge], 0.0, 1.0)
        heading = np.arctan2(v[r, j, 1], v[r, j, 0])
        return edge, frac, d[r, j], heading

    @property
    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """The least and greatest local xy (2,) of the rails."""
        return self._xy.min(0), self._xy.max(0)

    def gauge_of(self, edge: int, default: float) -> float:
        """The gauge (m, inner faces) of edge ``edge`` from its way's OSM ``gauge`` tag, or
        ``default`` (the ``classical.rails.gauge`` setting) where the way has none."""
        g = float(self.gauge[edge]) if 0 <= edge < len(self.gauge) else float("nan")
        return g if np.isfinite(g) and g > 0 else default

    def edges_near(
        self,
        xy: np.ndarray,
        slack: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Edges passing within ``slack`` m of the nearest one to ``xy`` (2,): (edge, frac,
        distance), nearest first; one row per edge."""
        xy = np.asarray(xy, np.float64).reshape(2)
        _, _, d0, _ = self.nearest(xy[None])
        pts = self._tree.query_ball_point(xy, float(d0[0]) + slack + self.cfg.densify_m)
        rows = [(e, *self.project_onto(xy, e)) for e in np.unique(self._edge_of[pts]).tolist()]
        rows = sorted(r for r in rows if r[2] <= d0[0] + slack) or [(-1, 0.0, np.inf)]
        rows.sort(key=lambda r: r[2])
        e, f, d = (np.array(c) for c in zip(*rows, strict=True))
        return e.astype(np.int64), f.astype(np.float64), d.astype(np.float64)

    def project_onto(self, xy: np.ndarray, edge: int) -> tuple[float, float]:
        """(frac, distance) of the point on edge ``edge`` nearest to ``xy`` (2,)."""
        e = self.edges[edge]
        p, v = e.xy[:-1], np.diff(e.xy, axis=0)
        vv = np.maximum(np.einsum("ij,ij->i", v, v), 1e-12)
        t = np.clip(np.einsum("ij,ij->i", np.asarray(xy) - p, v) / vv, 0.0, 1.0)
        d = np.linalg.norm(p + v * t[:, None] - xy, axis=1)
        j = int(np.argmin(d))
        s = e.s[j] + t[j] * (e.s[j + 1] - e.s[j])
        return float(s / e.length), float(d[j])
