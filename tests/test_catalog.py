"""The tile catalogue: headers only, recursive, footprints as GeoJSON, one CRS."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pyproj
import pytest
from lasfiles import RD, make_las

from railseg.catalog import index, write_index
from railseg.cli import main
from railseg.errors import InputError
from railseg.io.las import write_points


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
    monkeypatch.chdir(tmp_path)
    main(["catalog", str(tmp_path / "s")])
    out = capsys.readouterr().out
    assert "510" in out and "EPSG:28992" in out and "duplicate" in out
    assert (tmp_path / "s_catalog.geojson").is_file()
