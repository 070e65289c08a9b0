"""The cheaper context of a buffered tile gives the same outputs as before.

- A neighbour is decoded for x, y, z and the code only: the same points and values as a read
  of every field.
- A tile read whole leaves its border strip in the cache (``remember``): a neighbour run after
  it takes its points from there, unopened, and gets what a read would give.
- The classifier labels and scores the first ``own`` points only: exactly what classifying
  everything and keeping those points gives.
"""

from __future__ import annotations

import laspy
import numpy as np
import pytest
from lasfiles import RD, make_las

import railseg.io.buffer as buf
from railseg import classes
from railseg.classical import classify
from railseg.classical.config import ClassicalConfig
from railseg.config import Settings
from railseg.io.las import read_tile, write_points
from railseg.segment_tile import segment_file

SIDE = 50.0


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("fields")
    out = {}
    for k, (ext, fmt) in enumerate([(".laz", 6), (".laz", 7), (".laz", 1), (".las", 6)]):
        p = root / f"t{k}{ext}"
        make_las(p, n=4000, point_format=fmt, origin=RD + [k * SIDE, 0, 0], seed=k, extra=k == 0)
        out[k] = p
    return out


def _same(a, b) -> bool:
    return a[0].tobytes() == b[0].tobytes() and a[1].tobytes() == b[1].tobytes()


def test_decoding_four_fields_reads_the_same_points(files, monkeypatch):
    lo, hi = RD[:2] + [SIDE, 0], RD[:2] + [2 * SIDE, SIDE]
    paths = list(files.values())
    got = buf.read_buffer(paths, lo, hi, 12.0, cache=None)
    monkeypatch.setattr(buf, "XYZC", laspy.DecompressionSelection.all())
    want = buf.read_buffer(paths, lo, hi, 12.0, cache=None)
    assert len(got[1]) > 1000 and _same(got, want)


@pytest.mark.parametrize("k", [0, 1, 2, 3])
def test_a_remembered_strip_answers_as_a_read(files, monkeypatch, k):
    p, cache = files[k], buf.StripCache()
    tile = read_tile(p)
    buf.remember(buf.file_key(p, 10.0), tile.xyz, tile.classification, tile.header.mins,
                 tile.header.maxs, cache)  # fmt: skip
    opened = []
    real = buf.open_chunks
    monkeypatch.setattr(buf, "open_chunks", lambda path, *a, **kw: opened.append(path) or real(
        path, *a, **kw))  # fmt: skip
    for dx in (-1, 1):  # the tiles on either side
        lo = RD[:2] + [(k + dx) * SIDE, 0]
        got = buf.read_buffer([p], lo, lo + SIDE, 10.0, cache=cache)
        assert not opened and cache.hits == (1 if dx < 0 else 2)
        want = buf.read_buffer([p], lo, lo + SIDE, 10.0, cache=None)
        assert len(got[1]) > 100 and _same(got, want)
        opened.clear()


def test_a_changed_file_is_not_remembered(files, tmp_path):
    p = tmp_path / "c.laz"
    make_las(p, n=500, origin=RD, seed=3)
    key, tile, cache = buf.file_key(p, 10.0), read_tile(p), buf.StripCache()
    make_las(p, n=600, origin=RD, seed=4)
    buf.remember(key, tile.xyz, tile.classification, tile.header.mins, tile.header.maxs, cache)
    assert not cache.strips


def test_own_points_classified_as_with_everything(small_tile):
    xyz, codes = small_tile["xyz"], small_tile["input_codes"]
    order = np.argsort(xyz[:, 1] > 30.0, kind="stable")  # the south half first: the tile
    xyz, codes = xyz[order], codes[order]
    n = int((xyz[:, 1] <= 30.0).sum())  # the tracks run north
    full = classify(xyz, codes, ClassicalConfig())
    part = classify(xyz, codes, ClassicalConfig(), own=n)
    assert (full[0][n:] == classes.RAIL).any() and (full[0][:n] == classes.RAIL).any()
    assert part[0].tobytes() == full[0][:n].tobytes()
    assert part[1].tobytes() == full[1][:n].tobytes()


def test_grid_outputs_the_same_with_strips_remembered(small_tile, tmp_path, monkeypatch):
    """A 2 x 2 grid of the small tile: run in order with one cache (the first tile decodes its
    neighbours, the rest decode nothing) and, tile by tile, with the cache emptied."""
    t = read_tile(small_tile["input"])
    mid = t.origin[:2] + 30.0
    grid = tmp_path / "grid"
    grid.mkdir()
    names = []
    for i in (0, 1):
        for j in (0, 1):
            m = ((t.xyz[:, 0] >= mid[0]) == i) & ((t.xyz[:, 1] >= mid[1]) == j)
            names.append(grid / f"q{i}{j}.laz")
            write_points(names[-1], t.xyz[m], classification=t.classification[m])
    settings = Settings()
    opened = []
    real = buf.open_chunks
    monkeypatch.setattr(buf, "open_chunks", lambda path, *a, **kw: opened.append(path) or real(
        path, *a, **kw))  # fmt: skip
    for run in ("kept", "fresh"):
        (tmp_path / run).mkdir()
        buf.STRIPS.clear()
        opened.clear()
        for src in names:
            if run == "fresh":
                buf.STRIPS.clear()
            near = tuple(p for p in names if p != src)
            segment_file(src, tmp_path / run / src.name, settings, "classical", near)
        assert len(opened) == (3 if run == "kept" else 12)
    for src in names:
        assert (tmp_path / "kept" / src.name).read_bytes() == (
            tmp_path / "fresh" / src.name
        ).read_bytes()
    buf.STRIPS.clear()
