"""The gauge is a setting: rails, sleepers, the tile json and the OSM tag follow it."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from synthetic.tiles import make_tile

HEAD = 0.072  # rail-head width: head centres lie gauge + HEAD apart
STRAIGHT = {"curve_prob": 0.0, "max_grade": 0.0}
BARE = {"electrified": False, "trees_per_ha": 0.0, "shrubs_per_ha": 0.0, "station": False,
        "overbridge": False, "level_crossing": False, "tunnel": False, "turnouts": 0,
        "parked_trains": 0}  # fmt: skip


def _head_separation(gauge: float) -> tuple[float, dict]:
    """Distance between the two rail-head centre lines, from the truth rail points (code 10)."""
    # an ideal tile: the generator's geometry is measured here, not the sensor
    pts, scene, meta = make_tile(8, 0, size=80.0, density=60.0, n_tracks=1, gauge=gauge,
                                 scene_overrides=BARE, corridor_overrides=STRAIGHT,
                                 ideal=True)  # fmt: skip
    xyz = pts["xyz"] - np.asarray(meta["origin"])
    rail = xyz[pts["classification"] == 10]
    ax = scene.axes[0]
    _, i = cKDTree(ax.xyz[:, :2]).query(rail[:, :2])
    lat = np.einsum("ij,ij->i", rail[:, :2] - ax.xyz[i, :2], ax.normals()[i])
    head = np.abs(rail[:, 2] - ax.xyz[i, 2]) < 0.03  # the head top, not web or foot
    left, right = lat[head & (lat > 0)], lat[head & (lat < 0)]
    assert len(left) > 30 and len(right) > 30
    return float(np.median(left) - np.median(right)), meta


@pytest.mark.parametrize("gauge", [1.000, 1.668])
def test_rail_heads_lie_gauge_plus_head_width_apart(gauge):
    sep, meta = _head_separation(gauge)
    assert sep == pytest.approx(gauge + HEAD, abs=0.01)
    assert meta["gauge_m"] == gauge == meta["scene"]["params"]["gauge"]
    sleeper = meta["scene"]["params"]["sleeper_length"]
    assert 2.5 * gauge / 1.435 <= sleeper <= 2.6 * gauge / 1.435  # sleepers scale with it


def test_default_gauge_is_standard():
    _, _, meta = make_tile(8, 0, size=12.0, density=2.0)
    assert meta["gauge_m"] == 1.435


def test_osm_gauge_tag(tmp_path):
    from synthetic.network import build_network
    from synthetic.osm import LocalFrame, write_osm

    rng = np.random.default_rng(0)
    net = build_network(rng, 800.0)
    frame = LocalFrame("EPSG:25832", (500000.0, 5700000.0, 0.0))
    write_osm(tmp_path / "map.osm", net, np.zeros((0, 3)), frame, rng, gauge=1.668)
    text = (tmp_path / "map.osm").read_text()
    assert 'k="gauge" v="1668"' in text and 'v="1435"' not in text
