"""The Tile flows from read_tile to write_prediction: one open and one decode of the input."""

from __future__ import annotations

import builtins
import io
import os
from pathlib import Path

import laspy
import numpy as np
import pytest
from lasfiles import make_las

from railseg.io import las as L


@pytest.fixture
def count_opens(monkeypatch):
    """Count every open (builtins/io/os) of a given file, by its resolved path."""
    counts: dict[Path, int] = {}

    def wrap(fn):
        def opener(file, *args, **kwargs):
            if isinstance(file, str | bytes | os.PathLike):
                key = Path(os.fsdecode(file)).resolve()
                counts[key] = counts.get(key, 0) + 1
            return fn(file, *args, **kwargs)

        return opener

    monkeypatch.setattr(builtins, "open", wrap(builtins.open))
    monkeypatch.setattr(io, "open", wrap(io.open))
    monkeypatch.setattr(os, "open", wrap(os.open))

    def count(path: Path | None = None) -> int:
        """Opens of ``path`` so far; without a path, reset the counts."""
        if path is None:
            counts.clear()
            return 0
        return counts.get(Path(path).resolve(), 0)

    return count


@pytest.fixture
def count_decodes(monkeypatch):
    """The point counts of every chunk read by any LasReader (for LAZ, a decompression)."""
    calls = []
    original = laspy.LasReader.read_points

    def read_points(self, n):
        points = original(self, n)
        calls.append(len(points))
        return points

    monkeypatch.setattr(laspy.LasReader, "read_points", read_points)
    return calls


@pytest.mark.parametrize("suffix", [".las", ".laz"])
def test_one_open_and_one_decode_of_the_input(tmp_path, suffix, count_opens, count_decodes):
    src = tmp_path / f"in{suffix}"
    make_las(src, n=2500, point_format=6, extra=True)
    count_opens()
    count_decodes.clear()
    tile = L.read_tile(src, chunk_size=1000)
    decoded_by_read = sum(count_decodes)
    L.write_prediction(tile, tmp_path / f"out{suffix}", np.zeros(len(tile), np.uint8))
    assert count_opens(src) == 1
    assert decoded_by_read == sum(count_decodes) == 2500  # every point decoded once, no more
    # the counter sees opens: the old path form opens the input again (header, then points)
    L.write_prediction(src, tmp_path / f"again{suffix}", np.zeros(len(tile), np.uint8))
    assert count_opens(src) == 3
    assert len(laspy.read(tmp_path / f"out{suffix}").points) == 2500


@pytest.mark.parametrize("suffix", [".las", ".laz"])
def test_tile_form_equals_path_form(tmp_path, suffix):
    src = tmp_path / f"k{suffix}"
    make_las(src, n=2500, point_format=1, extra=True)
    tile = L.read_tile(src, chunk_size=700)
    assert [len(r) for r in tile.records] == [700, 700, 700, 400]
    idx = np.random.default_rng(0).integers(0, 5, 2500).astype(np.uint8)
    probs = np.random.default_rng(1).dirichlet(np.ones(5), 2500)
    L.write_prediction(src, tmp_path / f"a{suffix}", idx, probs)  # old form: streams src
    L.write_prediction(tile, tmp_path / f"b{suffix}", idx, probs)
    streamed = L.read_tile(src, keep_records=False)
    assert streamed.records is None
    L.write_prediction(streamed, tmp_path / f"c{suffix}", idx, probs)
    a, b, c = (laspy.read(tmp_path / f"{k}{suffix}") for k in "abc")
    assert a.points.array.tobytes() == b.points.array.tobytes() == c.points.array.tobytes()


def test_records_that_do_not_hold_the_tile_are_refused(tmp_path):
    src = tmp_path / "r.las"
    make_las(src, n=2500)
    tile = L.read_tile(src, chunk_size=700)
    tile.records = tile.records[:2]
    with pytest.raises(ValueError, match="records"):
        L.write_prediction(tile, tmp_path / "o.las", np.zeros(2500, np.uint8))
    assert not (tmp_path / "o.las").exists()


def test_wrong_prediction_length_is_refused(tmp_path):
    src = tmp_path / "r.las"
    make_las(src, n=100)
    with pytest.raises(ValueError, match="predictions"):
        L.write_prediction(L.read_tile(src), tmp_path / "o.las", np.zeros(10, np.uint8))
