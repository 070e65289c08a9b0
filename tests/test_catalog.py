"""The tile catalogue: headers only, recursive, footprints as GeoJSON, one CRS."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pyproj
import pytest
from lasfiles import RD, make_las

from railseg.cli import main
from railseg.errors import InputError
from railseg.io.las import write_points
from railseg.survey.catalog import index, write_index


def _grid(folder, n=2, size=50.0, crs="EPSG:28992"):
    """n x n tiles of ``size`` m side by side, a few points each, in ``crs``."""
    folder.mkdir(parents=True, exist_ok=True)
    wkt = pyproj.CRS(crs).to_wkt()
    for i in range(n):
        for j in range(n):
            rng = np.random.default_rng(i * n + j)
            lo = RD + [i * size, j * size, 0.0]
            xyz = lo + rng.uniform([0, 0, 0], [size, size, 5], (100, 3))
            xyz[:2] = lo + [[0, 0, 0], [size - 0.001, size - 0.001, 5]]  # the full footprint
            write_points(folder / f"t_{i}_{j}.laz", xyz, crs_wkt=wkt)


def test_index_reads_headers_recursively_and_writes_geojson(tmp_path):
    _grid(tmp_path / "survey" / "a", n=2)
    _grid(tmp_path / "survey" / "b", n=1)  # t_0_0 again, one folder down: a duplicate
    (tmp_path / "survey" / "notes.txt").write_text("x")
    cat = index(tmp_path / "survey")
    assert len(cat.tiles) == 5 and cat.points == 500 and cat.epsg == 28992
    assert [p.name for p, _ in cat.skipped] == []
    dups = cat.duplicates()
    assert len(dups) == 1 and {d.path.parent.name for d in dups[0]} == {"a", "b"}
    t00 = next(t for t in cat.tiles if t.path.parent.name == "a" and t.path.name == "t_0_0.laz")
    names = sorted(t.path.name for t in cat.neighbours(t00, 1.0))
    assert names == ["t_0_0.laz", "t_0_1.laz", "t_1_0.laz", "t_1_1.laz"]  # diagonal touches
    out = write_index(cat, tmp_path / "idx.geojson")
    gj = json.loads(out.read_text())
    assert gj["type"] == "FeatureCollection" and len(gj["features"]) == 5
    assert gj["crs"]["properties"]["name"].endswith("28992")
    ring = gj["features"][0]["geometry"]["coordinates"][0]
    assert ring[0] == ring[-1] and len(ring) == 5


def test_mixed_crs_is_refused(tmp_path):
    _grid(tmp_path / "s" / "rd", n=1, crs="EPSG:28992")
    _grid(tmp_path / "s" / "utm", n=1, crs="EPSG:32631")
    with pytest.raises(InputError, match="more than one CRS"):
        index(tmp_path / "s")


def test_bad_tiles_are_skipped_not_fatal(tmp_path):
    _grid(tmp_path / "s", n=1)
    (tmp_path / "s" / "broken.las").write_bytes(b"LASF" + b"\0" * 30)
    cat = index(tmp_path / "s")
    assert len(cat.tiles) == 1 and [p.name for p, _ in cat.skipped] == ["broken.las"]
    with pytest.raises(InputError):
        index(tmp_path / "nothing-here")


def test_catalog_command(tmp_path, capsys, monkeypatch):
    _grid(tmp_path / "s", n=2)
    shutil.copy(tmp_path / "s" / "t_0_0.laz", tmp_path / "s" / "copy.laz")
    make_las(tmp_path / "s" / "x.las", n=10)  # same CRS (RD) as the grid
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    main(["catalog", str(tmp_path / "s")])
    out = capsys.readouterr().out
    assert "510" in out and "EPSG:28992" in out and "duplicate" in out
    assert (tmp_path / "s_catalog.geojson").is_file()  # beside the folder, not in the cwd
    assert list(elsewhere.iterdir()) == []


def test_a_tile_without_crs_beside_named_ones_keeps_the_crs_and_warns(tmp_path, capsys):
    _grid(tmp_path / "s", n=1, crs="EPSG:7415")
    xyz = RD + np.random.default_rng(1).uniform(0, 5, (50, 3)) + [100.0, 0.0, 0.0]
    write_points(tmp_path / "s" / "a_bare.laz", xyz)  # first by path, and names no CRS
    cat = index(tmp_path / "s")
    assert cat.tiles[0].crs is None and cat.epsg == 7415
    assert [t.path.name for t in cat.without_crs] == ["a_bare.laz"]
    main(["catalog", str(tmp_path / "s"), "--index", str(tmp_path / "i.geojson")])
    out, err = capsys.readouterr()
    assert "EPSG:7415" in out and "1 tile(s) name no CRS (a_bare.laz)" in err
    gj = json.loads((tmp_path / "i.geojson").read_text())
    assert gj["crs"]["properties"]["name"].endswith("7415")


# --- the footprint index against the brute-force answers ---------------------------------

from pathlib import Path  # noqa: E402

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from railseg.survey.batch import duplicate_notes  # noqa: E402
from railseg.survey.catalog import Catalog  # noqa: E402
from railseg.survey.neighbours import (  # noqa: E402
    FootprintIndex,
    TileInfo,
    duplicate_pairs,
    neighbour_table,  # noqa: E402
)


def _info(k, x0, y0, w, h):
    return TileInfo(Path(f"/s/t{k:04d}.laz"), (x0, y0, 0.0), (x0 + w, y0 + h, 1.0), 1, 6,
                    None, None, 1, 1)  # fmt: skip


@st.composite
def _layouts(draw):
    """Tiles on a jittered grid, some copied (duplicates, within 1 cm), some odd: larger,
    overlapping, of zero size, inverted, unbounded."""
    n = draw(st.integers(0, 40))
    side = draw(st.sampled_from([1.0, 50.0, 100.0, 500.0]))
    coord = st.floats(-3 * side, 3 * side, allow_nan=False)
    tiles = []
    for k in range(n):
        kind = draw(st.sampled_from(["grid"] * 6 + ["copy", "big", "point", "inverted", "inf"]))
        if kind == "copy" and tiles:
            src = draw(st.sampled_from(tiles))
            d = draw(st.floats(-0.012, 0.012))
            tiles.append(_info(k, src.mins[0] + d, src.mins[1], src.maxs[0] - src.mins[0],
                               src.maxs[1] - src.mins[1]))  # fmt: skip
            continue
        x, y = draw(coord), draw(coord)
        if kind == "grid":
            i, j = draw(st.integers(-3, 3)), draw(st.integers(-3, 3))
            x, y = i * side + draw(st.floats(-1, 1)), j * side + draw(st.floats(-1, 1))
            w = h = side
        elif kind == "big":
            w, h = draw(st.floats(0, 20 * side)), draw(st.floats(0, 20 * side))
        elif kind == "point":
            w = h = 0.0
        elif kind == "inverted":
            w, h = -draw(st.floats(0, side)), draw(st.floats(-side, side))
        else:
            x, w, h = float("-inf"), float("inf"), side
        tiles.append(_info(k, x, y, w, h))
    return tiles


def _brute_neighbours(infos, buffer):
    table = {}
    for a in infos:
        keep = []
        for b in infos:
            if b.path == a.path or not a.overlaps(b, buffer) or a.same_area(b):
                continue
            if not any(b.same_area(c) for c in keep):
                keep.append(b)
        table[a.path] = tuple(b.path for b in keep)
    return table


def _brute_groups(infos):
    groups = []
    for a in infos:
        group = next((g for g in groups if g[0].same_area(a)), None)
        if group is None:
            groups.append([a])
        else:
            group.append(a)
    return [[t.path.name for t in g] for g in groups if len(g) > 1]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_layouts(), st.sampled_from([0.0, 0.005, 1.0, 20.0, 120.0, 5000.0]))
def test_footprint_index_matches_brute_force(infos, buffer):
    assert neighbour_table(infos, buffer) == _brute_neighbours(infos, buffer)
    grid = FootprintIndex(infos)
    for a in infos:
        want = [i for i, b in enumerate(infos) if a.overlaps(b, buffer)]
        assert grid.near(a, buffer) == want
    pairs = [(a, b) for i, a in enumerate(infos) for b in infos[i + 1 :] if a.same_area(b)]
    assert duplicate_pairs(infos) == pairs
    cat = Catalog(Path("/s"), list(infos))
    assert cat.duplicates() == pairs
    for a in infos[:5]:
        brute = [b for b in infos if b.path != a.path and a.overlaps(b, buffer)]
        assert cat.neighbours(a, buffer) == brute
    groups = _brute_groups(infos)
    notes = duplicate_notes(infos, most=1000)
    assert notes == [
        f"duplicate tiles (same footprint): {', '.join(g)}; all are written, none is read "
        "as another's context"
        for g in groups
    ]


def test_footprint_index_is_fast_on_10000_tiles():
    """A 100 x 100 block of 500 m tiles: the neighbour table in well under a second or two
    (the brute force took minutes)."""
    import time

    infos = [_info(i * 100 + j, i * 500.0, j * 500.0, 500.0, 500.0)
             for i in range(100) for j in range(100)]  # fmt: skip
    t0 = time.perf_counter()
    table = neighbour_table(infos, 20.0)
    dups = duplicate_pairs(infos)
    seconds = time.perf_counter() - t0
    assert len(table[infos[0].path]) == 3 and len(table[infos[5050].path]) == 8 and not dups
    assert seconds < 10, seconds
