"""Survey-scale runs: resume from the manifest, buffered neighbours, Dask against serial."""

from __future__ import annotations

import json
import os
from pathlib import Path

import laspy
import numpy as np
import pytest
from cliruns import run_cli as _run

from railseg.io.las import write_points
from railseg.survey.manifest import NAME


def _cut(small_tile, folder):
    """The small tile cut into a 2 x 2 grid of sub-tiles (every dimension of interest kept)."""
    las = laspy.read(small_tile["input"])
    x, y = np.asarray(las.x), np.asarray(las.y)
    mx, my = np.median(x), np.median(y)
    folder.mkdir()
    for i, xs in enumerate((x < mx, x >= mx)):
        for j, ys in enumerate((y < my, y >= my)):
            k = xs & ys
            xyz = np.column_stack([x[k], y[k], np.asarray(las.z)[k]])
            write_points(folder / f"sub_{i}{j}.laz", xyz, classification=las.classification[k])
    return folder


def test_rerun_skips_what_is_done_and_redoes_what_changed(small_tile, tmp_path, capsys):
    inp = _cut(small_tile, tmp_path / "in")
    out = tmp_path / "out"
    assert _run(["segment", inp, out, "--no-progress"]) == 0
    manifest = json.loads((out / NAME).read_text())
    assert sorted(manifest["tiles"]) == ["sub_00.laz", "sub_01.laz", "sub_10.laz", "sub_11.laz"]
    assert {e["status"] for e in manifest["tiles"].values()} == {"done"}
    before = {p.name: p.stat().st_mtime_ns for p in out.glob("*.laz")}
    capsys.readouterr()
    assert _run(["segment", inp, out, "--no-progress"]) == 0
    assert "up to date (skipped)" in capsys.readouterr().err
    assert before == {p.name: p.stat().st_mtime_ns for p in out.glob("*.laz")}
    os.utime(inp / "sub_01.laz", ns=(1, 1))  # a changed input is redone
    assert _run(["segment", inp, out, "--no-progress"]) == 0
    after = {p.name: p.stat().st_mtime_ns for p in out.glob("*.laz")}
    assert [n for n in after if after[n] != before[n]] == ["sub_01.laz"]
    assert _run(["segment", inp, out, "--no-progress", "--buffer", "5"]) == 0  # other settings
    assert all(p.stat().st_mtime_ns != after[p.name] for p in out.glob("*.laz"))


def test_buffer_keeps_own_points_in_order_and_helps_edges(small_tile, tmp_path):
    inp = _cut(small_tile, tmp_path / "in")
    for buffer in ("0", "20"):
        assert (
            _run(["segment", inp, tmp_path / f"b{buffer}", "--no-progress", "--buffer", buffer])
            == 0
        )
    for sub in inp.glob("*.laz"):
        src = laspy.read(sub)
        for buffer in ("0", "20"):
            got = laspy.read(tmp_path / f"b{buffer}" / sub.name)
            assert len(got.points) == len(src.points)
            assert (np.asarray(got.X) == np.asarray(src.X)).all()
    rail = lambda d: sum(int((laspy.read(p).classification == 10).sum()) for p in d.glob("*.laz"))  # noqa: E731
    assert rail(tmp_path / "b20") >= rail(tmp_path / "b0")


@pytest.mark.parametrize(
    "extra", [("--workers", "2"), ("--workers", "2", "--scheduler", "local")], ids=["pool", "dask"]
)
def test_two_workers_match_serial_byte_for_byte(small_tile, tmp_path, extra):
    """A process pool of 2 (``--workers 2``) and a Dask LocalCluster of 2 (``--scheduler
    local``) write what the serial run writes, byte for byte."""
    if "local" in extra:
        pytest.importorskip("dask.distributed")
    inp = _cut(small_tile, tmp_path / "in")
    assert _run(["segment", inp, tmp_path / "serial", "--no-progress"]) == 0
    assert _run(["segment", inp, tmp_path / "two", "--no-progress", *extra]) == 0
    names = sorted(p.name for p in (tmp_path / "serial").glob("*.laz"))
    assert names == sorted(p.name for p in (tmp_path / "two").glob("*.laz")) and len(names) == 4
    for name in names:
        assert (tmp_path / "serial" / name).read_bytes() == (tmp_path / "two" / name).read_bytes()


def test_largest_tiles_go_first():
    from railseg.config import Settings
    from railseg.survey.batch import TileJob
    from railseg.survey.dask_run import largest_first

    jobs = [TileJob(Path(f"{k}.laz"), Path("o"), Settings(), "classical", size=s)
            for k, s in enumerate((5, 9, 5, 1))]  # fmt: skip
    assert [j.src.name for j in largest_first(jobs)] == ["1.laz", "0.laz", "2.laz", "3.laz"]


def test_unreachable_scheduler_is_one_line(small_tile, tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    inp = _cut(small_tile, tmp_path / "in")
    code = _run(
        ["segment", inp, tmp_path / "o", "--scheduler", "tcp://127.0.0.1:9", "--no-progress"]
    )
    assert code == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "scheduler" in lines[0]
