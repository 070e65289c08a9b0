"""Survey runs with bad input: each problem is reported per tile and never stops the others.

A tile that cannot be read, or that changed during the run, fails alone; a neighbour that
cannot be read leaves its tile unbuffered with a warning; duplicate tiles are named in the run
and never read as each other's context; a full disk fails the tile being written.
"""

from __future__ import annotations

import errno
import json
import os
import shutil

import laspy
import numpy as np
import pytest
from cliruns import run_cli as _run
from tiledata import small_tile_data

import railseg.segment_tile
import railseg.survey.batch
import railseg.survey.manifest
from railseg.errors import OutputError
from railseg.io.las import write_points
from railseg.survey.manifest import NAME

SUBS = ["sub_00.laz", "sub_01.laz", "sub_10.laz", "sub_11.laz"]


def _cut(folder):
    """The small synthetic tile cut into a 2 x 2 grid of sub-tiles."""
    las = laspy.read(small_tile_data()["input"])
    x, y = np.asarray(las.x), np.asarray(las.y)
    mx, my = np.median(x), np.median(y)
    folder.mkdir(parents=True)
    for i, xs in enumerate((x < mx, x >= mx)):
        for j, ys in enumerate((y < my, y >= my)):
            k = xs & ys
            xyz = np.column_stack([x[k], y[k], np.asarray(las.z)[k]])
            write_points(folder / f"sub_{i}{j}.laz", xyz, classification=las.classification[k])
    return folder


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    """The four sub-tiles and their buffered outputs (default run.buffer) from a clean run."""
    root = tmp_path_factory.mktemp("grid")
    inp = _cut(root / "in")
    assert _run(["segment", inp, root / "ref", "--no-progress"]) == 0
    return inp, root / "ref"


def _codes(path):
    return np.asarray(laspy.read(path).classification)


def _lines(err: str, word: str) -> list[str]:
    return [ln for ln in err.splitlines() if word in ln]


def test_unreadable_tile_fails_alone(grid, tmp_path, capsys):
    inp = tmp_path / "in"
    shutil.copytree(grid[0], inp)
    data = (inp / "sub_11.laz").read_bytes()
    (inp / "sub_11.laz").write_bytes(data[: len(data) * 6 // 10])  # header intact, data cut
    (inp / "junk.laz").write_bytes(b"not a point cloud")  # no header at all
    out = tmp_path / "out"
    capsys.readouterr()
    assert _run(["segment", inp, out, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert sorted(p.name for p in out.glob("*.laz")) == SUBS[:3]
    assert any("sub_11.laz" in ln for ln in _lines(err, "skipped"))
    assert any("junk.laz" in ln for ln in err.splitlines())
    assert "Traceback" not in err and "2 of 5 tiles failed" in err
    # sub_11's header still gives its footprint, so its neighbours say they lost its points
    warned = _lines(err, "neighbour left out, edges run unbuffered")
    assert sorted(ln.split("warning: ")[1].split(":")[0] for ln in warned) == SUBS[:3]
    assert all("sub_11.laz" in ln for ln in warned)
    tiles = json.loads((out / NAME).read_text())["tiles"]
    assert tiles["sub_11.laz"]["status"] == "failed" and tiles["sub_00.laz"]["status"] == "done"


def test_unreadable_neighbour_means_the_tile_runs_unbuffered(grid, tmp_path):
    """The warned tiles get exactly what a run without that neighbour gives."""
    inp, alone = tmp_path / "in", tmp_path / "alone"
    shutil.copytree(grid[0], inp)
    shutil.copytree(grid[0], alone)
    (alone / "sub_11.laz").unlink()
    data = (inp / "sub_11.laz").read_bytes()
    (inp / "sub_11.laz").write_bytes(data[: len(data) // 2])
    assert _run(["segment", inp, tmp_path / "o1", "--no-progress"]) == 2
    assert _run(["segment", alone, tmp_path / "o2", "--no-progress"]) == 0
    for name in SUBS[:3]:
        assert (_codes(tmp_path / "o1" / name) == _codes(tmp_path / "o2" / name)).all(), name


def test_tile_changed_during_the_run_fails_and_is_redone(grid, tmp_path, monkeypatch, capsys):
    """Size or mtime that differs from planning (before reading or after writing) fails the
    tile with one line and leaves no output of it; the next run redoes it."""
    out = tmp_path / "out"
    inp = tmp_path / "in"
    shutil.copytree(grid[0], inp)
    process, segment = railseg.survey.batch.process_tile, railseg.segment_tile.segment_file

    def touched_before(job):  # changed between planning and processing
        if job.src.name == "sub_01.laz":
            os.utime(job.src, ns=(10**18, 10**18))
        return process(job)

    def touched_after(src, dst, *args):  # changed while it was being processed
        res = segment(src, dst, *args)
        if src.name == "sub_10.laz":
            with open(src, "ab") as f:
                f.write(b"\0")
        return res

    monkeypatch.setattr(railseg.survey.batch, "process_tile", touched_before)
    monkeypatch.setattr(railseg.segment_tile, "segment_file", touched_after)
    capsys.readouterr()
    assert _run(["segment", inp, out, "--no-progress"]) == 2
    err = capsys.readouterr().err
    changed = _lines(err, "changed")
    assert any("sub_01.laz" in ln and "skipped" in ln for ln in changed), err
    assert any("sub_10.laz" in ln and "skipped" in ln for ln in changed), err
    assert sorted(p.name for p in out.glob("*.laz")) == ["sub_00.laz", "sub_11.laz"]
    tiles = json.loads((out / NAME).read_text())["tiles"]
    assert tiles["sub_10.laz"]["status"] == "failed" and "changed" in tiles["sub_10.laz"]["error"]
    monkeypatch.undo()
    (inp / "sub_10.laz").write_bytes((grid[0] / "sub_10.laz").read_bytes())  # delivered again
    capsys.readouterr()
    assert _run(["segment", inp, out, "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert sorted(p.name for p in out.glob("*.laz")) == SUBS
    assert (out / "sub_10.laz").read_bytes() == (grid[1] / "sub_10.laz").read_bytes()


def test_duplicate_tiles_are_named_and_never_context(grid, tmp_path, capsys):
    inp = tmp_path / "in"
    shutil.copytree(grid[0], inp)
    shutil.copy(inp / "sub_00.laz", inp / "sub_00_again.laz")  # re-delivered, same footprint
    capsys.readouterr()
    assert _run(["segment", inp, tmp_path / "out", "--no-progress"]) == 0
    err = capsys.readouterr().err
    dup = _lines(err, "note: duplicate tiles")
    assert len(dup) == 1 and "sub_00.laz" in dup[0] and "sub_00_again.laz" in dup[0]
    for name in SUBS:  # the copy's points are not added to sub_00 (nor to the others) twice
        assert (tmp_path / "out" / name).read_bytes() == (grid[1] / name).read_bytes(), name
    assert (_codes(tmp_path / "out" / "sub_00_again.laz") == _codes(grid[1] / "sub_00.laz")).all()


def test_full_disk_fails_the_tile_being_written(grid, tmp_path, monkeypatch, capsys):
    write = railseg.segmentation.write_prediction

    def full(self, points):
        raise OSError(errno.ENOSPC, "No space left on device")

    def write_or_full(tile, dst, *args, **kw):
        if dst.name == "sub_01.laz":
            with monkeypatch.context() as m:
                m.setattr(laspy.LasWriter, "write_points", full)
                return write(tile, dst, *args, **kw)
        return write(tile, dst, *args, **kw)

    monkeypatch.setattr(railseg.segmentation, "write_prediction", write_or_full)
    out = tmp_path / "out"
    capsys.readouterr()
    assert _run(["segment", grid[0], out, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert sorted(p.name for p in out.glob("*.laz")) == ["sub_00.laz", "sub_10.laz", "sub_11.laz"]
    assert [ln for ln in _lines(err, "disk full") if "skipped" in ln][0].count("sub_01.laz") == 1
    assert sorted(os.listdir(out)) == [NAME, "sub_00.laz", "sub_10.laz", "sub_11.laz"]  # no temp
    tiles = json.loads((out / NAME).read_text())["tiles"]
    assert tiles["sub_01.laz"]["status"] == "failed" and "disk full" in tiles["sub_01.laz"]["error"]


def test_manifest_that_cannot_be_saved_is_a_warning(grid, tmp_path, monkeypatch, capsys):
    def full(self, entry):
        raise OutputError(f"{self.folder / NAME}: cannot write: disk full (no space left)")

    monkeypatch.setattr(railseg.survey.manifest.Manifest, "record", full)
    out = tmp_path / "out"
    capsys.readouterr()
    assert _run(["segment", grid[0], out, "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert sorted(p.name for p in out.glob("*.laz")) == SUBS
    warned = _lines(err, "manifest")
    assert len(warned) == 1 and "disk full" in warned[0] and "redo" in warned[0]
