"""ALS tiles: labels agree with the scene model, reproducible bytes, stripped input copy."""

from __future__ import annotations

import datetime
import json

import laspy
import numpy as np
import pytest
from scipy.spatial import cKDTree

from synthetic.tiles import generate_tiles, make_tile

SMALL = dict(size=60.0, density=12.0, n_tracks=2)
ON = dict(electrified=True, electrified_fraction=1.0, trees_per_ha=60.0, overbridge=False)


@pytest.fixture(scope="module")
def tile():
    pts, scene, meta = make_tile(11, 0, **SMALL, scene_overrides=ON, ideal=True)  # exact geometry
    xyz = pts["xyz"] - np.asarray(meta["origin"])
    return pts, xyz, scene, meta


def _dense(line: np.ndarray, step: float = 0.01) -> np.ndarray:
    s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))])
    q = np.arange(0, s[-1], step)
    return np.column_stack([np.interp(q, s, line[:, k]) for k in range(3)])


def test_rail_points_lie_on_the_rail_model(tile):
    pts, xyz, scene, _ = tile
    rail = xyz[pts["classification"] == 10]
    assert len(rail) > 50
    top = np.concatenate([_dense(r["top"]) for r in scene.rails])
    d, i = cKDTree(top[:, :2]).query(rail[:, :2])
    assert np.quantile(d, 0.99) < 0.08  # within the 150 mm foot of the profile
    dz = rail[:, 2] - top[i, 2]
    assert np.quantile(dz, 0.99) < 0.05 and np.quantile(dz, 0.01) > -0.22
    hw = scene.truth["params"]["rail_head_width"]
    on_head = (d < hw / 2) & (np.abs(dz) < 0.05)
    assert 0.2 < on_head.mean() < 1.0  # the head is only 72 mm wide: not all rail points


def test_wire_points_at_drawn_heights(tile):
    pts, xyz, scene, _ = tile
    p = scene.truth["params"]
    axes = np.concatenate([a.xyz for a in scene.axes])
    tree = cKDTree(axes[:, :2])
    cw = xyz[pts["classification"] == 14]
    assert 5 <= len(cw) < 0.01 * len(xyz)  # sparse, as in the seed data
    _, i = tree.query(cw[:, :2])
    h = cw[:, 2] - axes[i, 2]
    assert np.abs(h - p["contact_height"]).max() < 0.06
    mw = xyz[pts["classification"] == 64]
    assert len(mw) >= 5
    _, i = tree.query(mw[:, :2])
    h = mw[:, 2] - axes[i, 2] - p["contact_height"]
    assert h.max() < p["system_height"] + 0.06
    assert h.min() > p["system_height"] - max(s["sag"] for s in scene.truth["spans"]) - 0.06


def test_masts_have_instances_and_returns_are_consistent(tile):
    pts, _, scene, meta = tile
    cls, inst = pts["classification"], pts["instance"]
    assert np.all(inst[cls == 15] > 0)
    assert set(np.unique(inst[cls == 15])) <= {m["instance"] for m in scene.truth["masts"]}
    assert np.all(inst[np.isin(cls, [2, 10, 14, 64])] == 0)
    rn, nr = pts["return_number"], pts["number_of_returns"]
    assert np.all((rn >= 1) & (rn <= nr))
    assert (nr > 1).any()  # vegetation and wires give multiple returns
    assert (np.abs(pts["scan_angle"]) <= meta["als"]["max_scan_angle"] + 1e-3).all()
    area = meta["size_m"] ** 2
    first = (rn == 1).sum() / area
    assert 0.7 * SMALL["density"] < first < 1.3 * SMALL["density"]


def test_files_byte_identical_and_stripped_copy(tmp_path):
    a = generate_tiles(tmp_path / "a", tiles=1, seed=5, progress=False, size=50.0, density=8.0,
                       ground_preclassified=True, scene_overrides=ON)  # fmt: skip
    b = generate_tiles(tmp_path / "b", tiles=1, seed=5, progress=False, size=50.0, density=8.0,
                       ground_preclassified=True, scene_overrides=ON)  # fmt: skip
    assert [p.name for p in a] == ["tile_000.laz", "tile_000_input.laz", "tile_000.json"]
    for pa, pb in zip(a, b, strict=True):
        assert pa.read_bytes() == pb.read_bytes()
    truth, inp = laspy.read(a[0]), laspy.read(a[1])
    assert truth.header.creation_date == inp.header.creation_date == datetime.date(2026, 1, 1)
    assert truth.header.version.minor == 4 and truth.header.point_format.id >= 6
    assert "instance" in truth.point_format.extra_dimension_names
    assert "instance" not in inp.point_format.extra_dimension_names
    assert np.array_equal(truth.xyz, inp.xyz)
    assert set(np.unique(inp.classification)) <= {1, 2}
    assert np.array_equal(inp.classification == 2, truth.classification == 2)
    meta = json.loads(a[2].read_text())
    assert truth.header.x_min >= meta["origin"][0] - 1 and meta["n_points"] == len(truth)
    c = generate_tiles(tmp_path / "c", tiles=1, seed=6, progress=False, size=50.0, density=8.0)
    assert c[0].read_bytes() != a[0].read_bytes()


def test_als_sees_no_ground_under_the_tunnel_roof():
    pts, scene, meta = make_tile(0, 0, size=100.0, density=8.0, scene_overrides={"tunnel": True})
    tun = scene.tunnel
    assert tun is not None and meta["scene"]["tunnel"]["length"] >= 30
    xyz = pts["xyz"] - np.asarray(meta["origin"])
    cls = pts["classification"]
    # between the walls, more than 5 m in from the portals (scan angles reach a little inside)
    inner = tun.contains(xyz[:, :2], -5.0, outer=False)
    roof = tun.contains(xyz[:, :2], 0.0) & (cls == 1)
    assert inner.sum() > 100 and roof.sum() > 100
    assert not (inner & (cls == 2)).any()
    assert (xyz[inner, 2] > tun.ceiling_z(xyz[inner, :2])).all()  # only the roof is seen
