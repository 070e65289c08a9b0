"""Neighbours' points within a buffer: the border-strip cache gives exactly what a read gives.

A file is decoded once per process for all the tiles around it; every answer is the same
points, in the same order, as the same float64 values as reading the file again.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lasfiles import RD, make_las

import railseg.io.buffer as buf
from railseg.errors import InputError
from railseg.io.buffer import StripCache, read_buffer

SIDE = 50.0  # make_las writes points uniformly over 50 m x 50 m


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    """A 3 x 3 block of 50 m tiles in several formats, and one tile over the middle."""
    root = tmp_path_factory.mktemp("strips")
    paths = {}
    for i in range(3):
        for j in range(3):
            ext, fmt = (".las", 1) if (i + j) % 3 == 0 else (".laz", 6 + (i * 3 + j) % 2)
            p = root / f"t{i}{j}{ext}"
            make_las(
                p, n=3000, point_format=fmt, origin=RD + [i * SIDE, j * SIDE, 0], seed=i * 3 + j
            )
            paths[i, j] = p
    make_las(root / "over.laz", n=2000, origin=RD + [SIDE * 1.3, SIDE * 1.2, 0], seed=99)
    paths["over"] = root / "over.laz"
    return paths


def _same(a, b):
    return (
        a[0].dtype == b[0].dtype
        and a[1].dtype == b[1].dtype
        and a[0].shape == b[0].shape
        and a[0].tobytes() == b[0].tobytes()
        and a[1].tobytes() == b[1].tobytes()
    )


def _box(i, j):
    lo = RD[:2] + [i * SIDE, j * SIDE]
    return lo, lo + SIDE


def test_each_file_decoded_once_and_answers_unchanged(grid, monkeypatch):
    opened = []
    real = buf.open_chunks

    def counting(path, *a, **kw):
        opened.append(path.name)
        return real(path, *a, **kw)

    monkeypatch.setattr(buf, "open_chunks", counting)
    cache, cached_opens, reads = StripCache(), 0, 0
    for i in range(3):
        for j in range(3):
            near = [grid[a, b] for a in range(3) for b in range(3)
                    if (a, b) != (i, j) and abs(a - i) <= 1 and abs(b - j) <= 1]  # fmt: skip
            lo, hi = _box(i, j)
            opened.clear()
            got = read_buffer(near, lo, hi, 10.0, cache=cache)
            cached_opens += len(opened)
            want = read_buffer(near, lo, hi, 10.0, cache=None)
            reads += len(near)
            assert _same(got, want) and len(got[1]) > 0
    assert cached_opens == cache.misses == 9  # each file once, not once per tile around it
    assert reads == 40 and cache.hits == 31


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    boxes=st.lists(
        st.tuples(
            st.floats(-0.6, 2.6), st.floats(-0.6, 2.6), st.floats(0.0, 1.5), st.floats(0.0, 1.5)
        ),
        min_size=1,
        max_size=12,
    ),
    buffer=st.sampled_from([0.0, 1.0, 10.0, 24.9, 25.0, 30.0]),
    limit=st.sampled_from([0, 60_000, 10**9]),
)
def test_any_boxes_in_any_order_match_a_read(grid, boxes, buffer, limit):
    """Boxes anywhere (inside tiles, across them, over the inner box: a fallback read), with a
    cache too small for anything, for one strip, or for all."""
    cache = StripCache(limit)
    files = list(grid.values())
    for fx, fy, w, h in boxes:
        lo = RD[:2] + [fx * SIDE, fy * SIDE]
        hi = lo + [w * SIDE, h * SIDE]
        got = read_buffer(files, lo, hi, buffer, cache=cache)
        assert _same(got, read_buffer(files, lo, hi, buffer, cache=None))
        assert cache.nbytes <= max(limit, 0)


def test_a_changed_file_is_read_afresh(tmp_path):
    p = tmp_path / "n.laz"
    make_las(p, n=1000, origin=RD + [SIDE, 0, 0], seed=1)
    cache = StripCache()
    lo, hi = _box(0, 0)
    first = read_buffer([p], lo, hi, 10.0, cache=cache)
    make_las(p, n=1000, origin=RD + [SIDE, 0, 0], seed=2)  # same size, other points
    st = p.stat()
    os.utime(p, ns=(st.st_atime_ns, st.st_mtime_ns))
    second = read_buffer([p], lo, hi, 10.0, cache=cache)
    assert _same(second, read_buffer([p], lo, hi, 10.0, cache=None))
    assert not _same(first, second) and cache.misses == 2


def test_a_new_run_drops_the_strips_and_bad_files_raise(tmp_path, grid):
    lo, hi = _box(0, 0)
    buf.begin_run("run-a")
    read_buffer([grid[1, 0]], lo, hi, 10.0)
    assert buf.STRIPS.nbytes > 0
    buf.begin_run("run-a")
    assert buf.STRIPS.nbytes > 0
    buf.begin_run("run-b")
    assert buf.STRIPS.nbytes == 0 and not buf.STRIPS.strips
    bad = tmp_path / "bad.laz"
    bad.write_bytes(grid[1, 1].read_bytes()[:-500])  # truncated
    for _ in range(2):  # never cached: each read reports it
        with pytest.raises(InputError):
            read_buffer([bad], lo, hi, 10.0)
    with pytest.raises(InputError):
        read_buffer([tmp_path / "missing.laz"], lo, hi, 10.0)


def test_lru_keeps_within_the_limit(grid):
    cache = StripCache()
    lo, hi = _box(1, 1)
    read_buffer([grid[0, 0]], lo, hi, 10.0, cache=cache)
    one = cache.nbytes
    cache = StripCache(int(one * 2.5))
    files = [grid[k] for k in [(0, 0), (0, 1), (0, 2), (1, 0)]]
    for p in files:
        read_buffer([p], lo, hi, 10.0, cache=cache)
        assert cache.nbytes <= cache.limit
    assert len(cache.strips) == 2
    assert [k[0] for k in cache.strips] == [str(p) for p in files[-2:]]
    empty = read_buffer([], lo, hi, 10.0, cache=cache)
    assert empty[0].shape == (0, 3) and empty[1].dtype == np.uint8
