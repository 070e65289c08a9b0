"""OSM export read back with pyosmium: tags, shared switch nodes and injected map errors."""

import numpy as np
import osmium
import pytest

from synthetic.network import build_network
from synthetic.osm import LocalFrame, draw_frame, meander_field, write_osm


class _Reader(osmium.SimpleHandler):
    def __init__(self):
        super().__init__()
        self.nodes, self.ways = {}, {}

    def node(self, n):
        self.nodes[n.id] = (n.location.lat, n.location.lon, dict(n.tags))

    def way(self, w):
        self.ways[w.id] = ([nd.ref for nd in w.nodes], dict(w.tags))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    rng = np.random.default_rng(11)
    net, frame = build_network(rng, 1200.0), draw_frame(rng)
    masts = np.c_[rng.uniform(-200, 200, (200, 2)), np.zeros(200)]
    path = tmp_path_factory.mktemp("osm") / "map.osm"
    truth = write_osm(path, net, masts, frame, rng, p_missing=0.1, p_misplaced=0.1)
    r = _Reader()
    r.apply_file(str(path))
    return net, frame, masts, truth, r


def _local(frame, nodes, ids):
    lat = np.array([nodes[i][0] for i in ids])
    lon = np.array([nodes[i][1] for i in ids])
    return frame.from_wgs84(lat, lon)[:, :2]


def _dist_to_polyline(p, line):
    a, b = line[:-1, None, :2], line[1:, None, :2]
    ab = b - a
    u = np.clip(((p[None] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0, 1)
    return np.linalg.norm(a + u[..., None] * ab - p[None], axis=-1).min(0)


def test_ways_and_switches(exported):
    net, _, _, _, r = exported
    assert {w[1]["ref"] for w in r.ways.values()} == set(net.tracks)
    assert all(w[1]["railway"] == "rail" for w in r.ways.values())
    switches = [i for i, n in r.nodes.items() if n[2].get("railway") == "switch"]
    assert sorted(r.nodes[i][2]["ref"] for i in switches) == sorted(net.switches)
    for sw in switches:  # each switch joins ways: the reader has to split at shared nodes
        assert sum(sw in refs for refs, _ in r.ways.values()) == 2


def test_track_nodes_meander_within_bound(exported):
    net, frame, _, truth, r = exported
    for refs, tags in r.ways.values():
        xy = _local(frame, r.nodes, refs)
        d = _dist_to_polyline(xy, net.tracks[tags["ref"]].xyz)
        assert d.max() <= truth["meander_m"] + 0.01  # 7 decimals of a degree ~ 1 cm
        assert d.mean() > 0.02  # an error was injected


def test_masts_missing_and_misplaced(exported):
    _, frame, masts, truth, r = exported
    mast_nodes = {i for i, n in r.nodes.items() if n[2].get("power") == "catenary_mast"}
    assert len(mast_nodes) == len(masts) - len(truth["mast_missing"]) > 0
    ids = truth["mast_node_ids"]
    misplaced = dict(zip(truth["mast_misplaced"], truth["mast_shift_m"], strict=True))
    assert len(misplaced) > 0
    for k, nid in enumerate(ids):
        if nid is None:
            assert k in truth["mast_missing"]
            continue
        err = _local(frame, r.nodes, [nid])[0] - masts[k, :2]
        want = np.asarray(misplaced.get(k, [0.0, 0.0]))
        assert np.linalg.norm(err - want) < 0.02
        if k in misplaced:
            assert 1.0 - 0.02 < np.linalg.norm(err) < 3.0 + 0.02


def test_frame_round_trip_large_coordinates():
    frame = LocalFrame("EPSG:25832", (600123.0, 5801234.0, 42.0))
    xyz = np.random.default_rng(0).uniform(-3000, 3000, (100, 3))
    lat, lon, alt = frame.to_wgs84(xyz)
    assert 50 < lat.min() and lat.max() < 54 and 8 < lon.min() and lon.max() < 11
    np.testing.assert_allclose(frame.from_wgs84(lat, lon, alt), xyz, atol=1e-6)
    assert frame.to_json()["origin"] == [600123.0, 5801234.0, 42.0]


def test_meander_field_bounded_and_smooth():
    f = meander_field(np.random.default_rng(3), 0.3)
    xy = np.random.default_rng(4).uniform(-5000, 5000, (5000, 2))
    d = f(xy)
    assert np.linalg.norm(d, axis=1).max() <= 0.3 + 1e-12
    step = np.linalg.norm(f(xy + [1.0, 0.0]) - d, axis=1)
    assert step.max() < 0.3 * 2 * np.pi / 40 * 1.01  # bounded by the shortest wavelength
