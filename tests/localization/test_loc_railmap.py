"""The rail map: OSM reading (XML and PBF), projection, the graph, moves and queries."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from railseg.errors import InputError
from railseg.localization.fix_checks import check_near
from railseg.localization.frame import read_frame
from railseg.localization.osm import read_osm
from railseg.localization.railgraph import end_headings
from railseg.localization.railmap import RailMap, RailMapConfig
from synthetic.trip import generate_trip

HELSINKI = Path(__file__).resolve().parents[1] / "data" / "helsinki.osm.pbf"


@pytest.fixture(scope="module")
def trip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("trip")
    return generate_trip(out, seed=7, duration=2, progress=False, channels=4, columns=64)


@pytest.fixture(scope="module")
def helsinki() -> RailMap:
    return RailMap.from_osm(HELSINKI, 3067)


def _poses(trip: Path) -> np.ndarray:
    return np.loadtxt(trip / "poses.txt").reshape(-1, 3, 4)


def test_synthetic_map_follows_the_truth(trip: Path) -> None:
    m = RailMap.from_osm(trip / "map.osm", trip / "frame.json")
    meta = json.loads((trip / "trip.json").read_text())
    text = (trip / "map.osm").read_text()
    assert len(m.switches) == text.count('v="switch"') >= 1
    assert len(m.poles) == len(meta["masts"]) - len(meta["map_errors"]["mast_missing"])
    assert len(m.edges) > meta["map_errors"]["n_ways"]  # ways split at the switches
    assert np.allclose(m.gauge, meta["scene_params"]["gauge"])
    p = _poses(trip)
    edge, frac, dist, heading = m.nearest(p[:, :2, 3])
    assert dist.max() < 0.6  # the map meanders by at most 0.3 m
    yaw = np.arctan2(p[:, 1, 0], p[:, 0, 0])
    off = np.abs((heading - yaw + np.pi / 2) % np.pi - np.pi / 2)  # heading up to direction
    assert off.max() < np.radians(3)
    xy, _ = m.pose(edge, frac)
    assert np.allclose(np.linalg.norm(xy - p[:, :2, 3], axis=1), dist, atol=1e-6)
    check_near(m, p[0, :2, 3])
    with pytest.raises(InputError, match="no rail within 50 m"):
        check_near(m, p[0, :2, 3] + 500.0)


def test_helsinki_counts_and_projection(helsinki: RailMap) -> None:
    osm = read_osm(HELSINKI)
    assert len(osm.switch_ids) == 64 and len(osm.mast_ids) == 0
    assert osm.clipped_nodes > 0  # the extract clips ways at its boundary
    assert len({w.way_id for w in osm.ways}) == 138
    everything = read_osm(HELSINKI, ("rail", "tram", "light_rail", "subway"))
    assert len({w.way_id for w in everything.ways}) > 300
    m = helsinki
    assert len(m.edges) > 150 and 15_000 < m.length.sum() < 18_000
    lo, hi = np.vstack([e.xy for e in m.edges]).min(0), np.vstack([e.xy for e in m.edges]).max(0)
    assert 380_000 < lo[0] < hi[0] < 390_000 and 6_670_000 < lo[1] < hi[1] < 6_676_000
    assert np.allclose(m.gauge, 1.524)  # Finnish broad gauge, from the gauge tag
    assert sum(e.attrs.get("service") == "crossover" for e in m.edges) >= 5
    lon, lat = m.frame.to_wgs84(m.switches[:3])
    assert np.allclose(m.frame.to_local(lon, lat), m.switches[:3], atol=1e-6)
    assert 24.9 < lon.min() and lon.max() < 25.0 and 60.1 < lat.min() and lat.max() < 60.2


def test_helsinki_switch_legs_never_join(helsinki: RailMap) -> None:
    m, cfg = helsinki, RailMapConfig()
    heads = [end_headings(e, cfg.tangent_m) for e in m.edges]
    leave: dict[int, list[tuple[int, float]]] = {}
    for i, e in enumerate(m.edges):
        leave.setdefault(e.u, []).append((2 * i, heads[i][0]))
        leave.setdefault(e.v, []).append((2 * i + 1, heads[i][1] + np.pi))
    legs = 0
    for out in leave.values():
        for a, ha in out:
            for b, hb in out:
                gap = abs((ha - hb + np.pi) % (2 * np.pi) - np.pi)
                if a != b and gap < np.radians(30):  # two legs leaving a node the same way
                    legs += 1
                    assert b not in m.moves.succ[a ^ 1]  # arrive along a, leave along b: never
    assert legs >= 2 * 28
    sw = set(read_osm(HELSINKI).switch_ids.tolist())
    through = [n for n in sw if any(m.moves.count[d ^ 1] >= 2 for d, _ in leave.get(n, []))]
    assert len(through) >= 40  # a real choice of successor at most switches


def test_moves_are_continuous_through_switches(helsinki: RailMap) -> None:
    m, rng = helsinki, np.random.default_rng(3)
    k = 400
    edge, frac = rng.integers(0, len(m.edges), k), rng.random(k)
    dirn = rng.choice([-1, 1], k)
    xy, head = m.pose(edge, frac, dirn)
    moved = np.zeros(k)
    for _ in range(300):
        edge, frac, dirn = m.move(edge, frac, dirn, np.full(k, 2.0), rng)
        nxy, nhead = m.pose(edge, frac, dirn)
        step = np.linalg.norm(nxy - xy, axis=1)
        assert step.max() <= 2.0 + 1e-6  # never a jump to another track
        turn = np.abs((nhead - head + np.pi) % (2 * np.pi) - np.pi)
        assert turn[step > 1.9].max() < np.radians(30)
        moved += step
        xy, head = nxy, nhead
    assert (moved > 500).mean() > 0.3
    assert m.at_dead_end(edge, frac, dirn).any()  # some ran into the extract's clipped ends


def test_move_is_vectorised_reversible_and_seeded(helsinki: RailMap) -> None:
    m = helsinki
    rng = np.random.default_rng(1)
    e, f = rng.integers(0, len(m.edges), 50), rng.random(50)
    d = np.ones(50, np.int64)
    a = m.move(e, f, d, 30.0, np.random.default_rng(5))
    b = m.move(e, f, d, 30.0, np.random.default_rng(5))
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    half = 0.5 * m.length[e] * (1 - f)
    e1, f1, d1 = m.move(e, f, d, half, rng)  # stays on the edge
    assert np.array_equal(e1, e) and np.allclose(m.length[e] * (f1 - f), half)
    e2, f2, d2 = m.move(e1, f1, d1, -half, rng)  # and back
    assert np.array_equal(e2, e) and np.allclose(f2, f) and np.array_equal(d2, d)


def test_bad_maps_are_one_line(tmp_path: Path, trip: Path) -> None:
    with pytest.raises(InputError, match="map file not found"):
        RailMap.from_osm(tmp_path / "none.osm", 3067)
    (tmp_path / "empty.osm").write_text("")
    with pytest.raises(InputError, match="empty"):
        RailMap.from_osm(tmp_path / "empty.osm", 3067)
    (tmp_path / "junk.osm").write_text("not xml at all <<<")
    with pytest.raises(InputError, match="not a readable OSM"):
        RailMap.from_osm(tmp_path / "junk.osm", 3067)
    (tmp_path / "road.osm").write_text(
        '<osm version="0.6"><node id="1" lat="60.1" lon="24.9"/>'
        '<node id="2" lat="60.2" lon="24.9"/><way id="1"><nd ref="1"/><nd ref="2"/>'
        '<tag k="highway" v="primary"/></way></osm>'
    )
    with pytest.raises(InputError, match="no rail ways"):
        RailMap.from_osm(tmp_path / "road.osm", 3067)
    (tmp_path / "frame.json").write_text('{"crs": "EPSG:999999", "origin": [0, 0, 0]}')
    with pytest.raises(InputError, match="unknown CRS"):
        read_frame(tmp_path / "frame.json")
    with pytest.raises(InputError, match="unknown CRS"):
        RailMap.from_osm(trip / "map.osm", "EPSG:999999")
    with pytest.raises(InputError, match="not a projected"):
        RailMap.from_osm(trip / "map.osm", 4326)
    bare = tmp_path / "bare"
    bare.mkdir()
    (bare / "map.osm").write_bytes((trip / "map.osm").read_bytes())
    with pytest.raises(InputError, match="frame file not found"):
        RailMap.for_trip(bare)
    utm = RailMap.for_trip(bare, cfg=RailMapConfig(epsg=25832))  # no frame.json: EPSG code
    ref = RailMap.for_trip(trip)
    assert np.allclose(utm.edges[0].xy - ref.frame.origin[:2], ref.edges[0].xy, atol=1e-6)
