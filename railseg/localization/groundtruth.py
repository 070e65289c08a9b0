"""Ground truth from GNSS by look-ahead shortest-path map matching (seed 001, section IV-A).

The first fix is matched to the nearest edge. For every later fix L_i: a look-ahead fix at least
``lookahead_m`` away is matched to the nearest edge; the shortest path on the rail graph runs
from the last matched point to it; L_i is matched onto that path, and the scans between the two
fixes are placed along the path at constant speed. Used when a trip has no ``poses.txt``
(docs/architecture.md, "File formats").
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import networkx as nx
import numpy as np
from pydantic import Field

from railseg.errors import InputError
from railseg.localization.fix_checks import check_fixes
from railseg.localization.frame import Frame
from railseg.localization.railmap import RailMap
from railseg.localization.trip_io import GnssFixes, read_gnss, read_times
from railseg.section import Section


class GroundTruthConfig(Section):
    lookahead_m: float = Field(7.0, gt=0, description="distance to the look-ahead fix (m)")
    max_std_m: float = Field(10.0, gt=0, description="fixes with a larger std_m are dropped")
    max_offset_m: float = Field(
        15.0, gt=0, description="fixes farther than this from the matched path are dropped (m)"
    )
    target_slack_m: float = Field(
        1.5, ge=0, description="look-ahead targets: edges this much farther than the nearest"
    )
    rewind_offset_m: float = Field(
        3.0, gt=0, description="rms offset of the fixes a rewound path must keep (m)"
    )
    rewind_fixes: int = Field(
        30, ge=1, description="anchors the matching may rewind when a fix is unreachable"
    )
    max_path_factor: float = Field(
        3.0, gt=1, description="longest path searched, times the straight distance, plus 100 m"
    )


Piece = tuple[int, float, float, int]  # edge, s from, s to (m along the edge), direction


@dataclass
class GroundTruth:
    """Matched positions at each scan time; ``valid`` is False outside the fixes' time span."""

    t: np.ndarray
    xy: np.ndarray  # (N, 2) local
    z: np.ndarray  # (N,) from the GNSS altitude
    heading: np.ndarray  # (N,) direction of travel (rad)
    edge: np.ndarray
    frac: np.ndarray
    direction: np.ndarray
    valid: np.ndarray


def _path(
    m: RailMap, cur: tuple[int, float, int], target: tuple[int, float], limit: float
) -> tuple[list[Piece], float] | None:
    """Shortest path (pieces, length) from ``cur`` (edge, s, dir) to ``target`` (edge, s)."""
    e, s, d = cur
    et, st = target
    best: tuple[list[Piece], float] | None = None
    if e == et and (st - s) * d >= 0:
        best = [(e, s, st, d)], abs(st - s)
    code = 2 * e + (d < 0)
    rem = m.length[e] - s if d > 0 else s
    if rem > limit:
        return best
    dist, paths = nx.single_source_dijkstra(m.graph, code, cutoff=limit + m.length[et])
    for tc in (2 * et, 2 * et + 1):
        if tc not in dist or tc == code:
            continue
        dt = 1 - 2 * (tc % 2)
        last = st if dt > 0 else m.length[et] - st
        cost = rem + dist[tc] - m.length[et] + last
        if best is None or cost < best[1]:
            pieces: list[Piece] = [(e, s, m.length[e] if d > 0 else 0.0, d)]
            for c in paths[tc][1:-1]:
                ce, cd = c // 2, 1 - 2 * (c % 2)
                pieces.append(
                    (ce, 0.0 if cd > 0 else m.length[ce], m.length[ce] if cd > 0 else 0.0, cd)
                )
            pieces.append((et, 0.0 if dt > 0 else m.length[et], st, dt))
            best = pieces, cost
    return best


def _on_path(m: RailMap, pieces: list[Piece], xy: np.ndarray) -> tuple[float, float]:
    """(arc along the path, distance) of the path point nearest to ``xy``."""
    best, arc0 = (0.0, np.inf), 0.0
    for e, s0, s1, _ in pieces:
        lo, hi = min(s0, s1), max(s0, s1)
        f, _ = m.project_onto(xy, e)
        s = float(np.clip(f * m.length[e], lo, hi))
        p, _ = m.pose(np.array([e]), np.array([s / m.length[e]]))
        d = float(np.linalg.norm(p[0] - xy))
        if d < best[1]:
            best = (arc0 + abs(s - s0), d)
        arc0 += hi - lo
    return best


def _at(m: RailMap, pieces: list[Piece], arc: np.ndarray) -> tuple[np.ndarray, ...]:
    """(edge, frac, direction) at path arc lengths ``arc``."""
    lens = np.array([abs(b - a) for _, a, b, _ in pieces])
    cum = np.r_[0.0, np.cumsum(lens)]
    k = np.clip(np.searchsorted(cum, arc, side="right") - 1, 0, len(pieces) - 1)
    e = np.array([p[0] for p in pieces])[k]
    s0 = np.array([p[1] for p in pieces])[k]
    d = np.array([p[3] for p in pieces])[k]
    s = s0 + d * np.clip(arc - cum[k], 0, lens[k])
    return e, np.clip(s / m.length[e], 0, 1), d


def _lookahead(xy: np.ndarray, i: int, dist: float) -> int:
    far = np.flatnonzero(np.linalg.norm(xy[i + 1 :] - xy[i], axis=1) >= dist)
    return i + 1 + int(far[0]) if len(far) else len(xy) - 1


def _state(m: RailMap, pieces: list[Piece], arc: float) -> tuple[int, float, int]:
    e, f, d = _at(m, pieces, np.array([arc]))
    return int(e[0]), float(f[0] * m.length[e[0]]), int(d[0])


def _start(
    m: RailMap, fxy: np.ndarray, i: int, cfg: GroundTruthConfig, heading: float | None = None
) -> tuple[int, float, int]:
    """Fix ``i`` matched to the nearest edge; the direction that reaches the look-ahead fix by
    the shorter path (or, given ``heading``, the one closer to it)."""
    e, f, _, h = m.nearest(fxy[i : i + 1])
    e0, s0 = int(e[0]), float(f[0] * m.length[e[0]])
    if heading is not None:
        return e0, s0, 1 if np.cos(h[0] - heading) >= 0 else -1
    j = _lookahead(fxy, i, cfg.lookahead_m)
    te, tf, _, _ = m.nearest(fxy[j : j + 1])
    tgt = (int(te[0]), float(tf[0] * m.length[te[0]]))
    lim = cfg.max_path_factor * float(np.linalg.norm(fxy[j] - fxy[i])) + 100.0
    opts = [(p[1], d) for d in (1, -1) if (p := _path(m, (e0, s0, d), tgt, lim)) is not None]
    return e0, s0, min(opts)[1] if opts else 1


def _match(m: RailMap, ft: np.ndarray, fxy: np.ndarray, cfg: GroundTruthConfig) -> tuple:
    """Anchors (time, state, fix) and path segments (t0, t1, pieces, arc0, arc1) of the fixes.

    When the look-ahead fix cannot be reached from the last anchor (an earlier switch was
    matched onto the wrong leg), the matching rewinds up to ``rewind_fixes`` anchors."""
    anchors = [(ft[0], _start(m, fxy, 0, cfg), 0)]
    segs: list[tuple] = []
    stuck = 0
    for i in range(1, len(ft)):
        j = _lookahead(fxy, i, cfg.lookahead_m)
        ce, cf, _ = m.edges_near(fxy[j], cfg.target_slack_m)  # legs near a merge or split
        targets = [(int(e), float(f * m.length[e])) for e, f in zip(ce, cf, strict=True)]
        placed = False
        for back in range(1, min(len(anchors), cfg.rewind_fixes) + 1):
            t_a, st_a, _ = anchors[-back]
            here = m.pose(np.array([st_a[0]]), np.array([st_a[1] / m.length[st_a[0]]]))[0][0]
            lim = cfg.max_path_factor * float(np.linalg.norm(fxy[j] - here)) + 100.0
            found = next((p for t in targets if (p := _path(m, st_a, t, lim)) is not None), None)
            if found is None:
                continue
            pieces = found[0]
            redo = [a[2] for a in anchors[len(anchors) - back + 1 :]] + [i]
            on = np.array([_on_path(m, pieces, fxy[k]) for k in redo])
            arcs, ok = np.maximum.accumulate(on[:, 0]), on[:, 1] <= cfg.max_offset_m
            if not ok[-1]:
                break  # fix i is an outlier: skip it
            if back > 1 and np.sqrt(np.mean(on[ok, 1] ** 2)) > cfg.rewind_offset_m:
                continue  # the fixes since do not fit that path either
            del anchors[len(anchors) - back + 1 :]
            del segs[len(anchors) - 1 :]
            t_prev, a_prev = t_a, 0.0
            for k, a in zip(np.asarray(redo)[ok], arcs[ok], strict=True):
                segs.append((t_prev, ft[k], pieces, a_prev, a))
                anchors.append((ft[k], _state(m, pieces, a), int(k)))
                t_prev, a_prev = ft[k], a
            placed = True
            break
        stuck = 0 if placed else stuck + 1
        if stuck > cfg.rewind_fixes:  # lost: start again at this fix, heading kept
            st = anchors[-1][1]
            h = m.pose(np.array([st[0]]), np.array([st[1] / m.length[st[0]]]), np.array([st[2]]))
            anchors.append((ft[i], _start(m, fxy, i, cfg, float(h[1][0])), i))
            segs.append(None)  # no path across the gap: those scans stay invalid
            stuck = 0
    return anchors, segs


def ground_truth_from_gnss(
    m: RailMap, fixes: GnssFixes, times: np.ndarray, cfg: GroundTruthConfig | None = None
) -> GroundTruth:
    """Map-matched positions at ``times`` from GNSS ``fixes`` on the rail map ``m``."""
    cfg = cfg or GroundTruthConfig()
    keep = fixes.std <= cfg.max_std_m
    if not keep.any():
        raise InputError(fixes.source, f"no GNSS fix with std_m <= {cfg.max_std_m:g} m")
    ft, fxy, fz = fixes.t[keep], fixes.xy[keep], fixes.z[keep]
    check_fixes(m, fxy, fixes.source)
    times = np.asarray(times, np.float64)
    anchors, segs = _match(m, ft, fxy, cfg)
    n = len(times)
    edge, frac = np.zeros(n, np.int64), np.zeros(n)
    dirn, valid = np.ones(n, np.int64), np.zeros(n, bool)
    for q, ((t_a, st, _), seg) in enumerate(zip(anchors, [*segs, None], strict=True)):
        later = times >= (t_a if q else -np.inf)  # hold each anchor until a segment overwrites
        edge[later], frac[later], dirn[later] = st[0], st[1] / m.length[st[0]], st[2]
        valid[np.isclose(times, t_a)] = True
        if seg is None:
            continue
        t0, t1, pieces, a0, a1 = seg
        sel = (times > t0) & (times <= t1)
        a = a0 + (a1 - a0) * (times[sel] - t0) / (t1 - t0)
        edge[sel], frac[sel], dirn[sel] = _at(m, pieces, a)
        valid[sel] = True
    xy, heading = m.pose(edge, frac, dirn)
    z = np.interp(times, ft, fz)
    return GroundTruth(times, xy, z, heading, edge, frac, dirn, valid)


def ground_truth_for_trip(
    trip_dir: Path | str, m: RailMap, frame: Frame, cfg: GroundTruthConfig | None = None
) -> GroundTruth:
    """Ground truth of a trip folder from its ``gnss.csv`` and ``times.txt``."""
    trip_dir = Path(trip_dir)
    fixes = read_gnss(trip_dir / "gnss.csv", frame)
    return ground_truth_from_gnss(m, fixes, read_times(trip_dir / "times.txt"), cfg)
