"""Resume after SIGKILL: a real run over eight tiles killed half-way, then run again.

The killed run leaves no partial output (every file under its final name is whole), the rerun
skips the tiles the manifest records as done, and the outputs end byte-identical to those of
an uninterrupted run.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import laspy
import numpy as np
from cliruns import run_cli as _run
from tiledata import small_tile_data

from railseg.io.atomic import is_temp_name
from railseg.io.las import write_points
from railseg.survey.manifest import NAME

ROOT = Path(__file__).resolve().parents[1]


def _cut8(folder: Path) -> list[str]:
    """The small synthetic tile cut into a 4 x 2 grid of sub-tiles."""
    las = laspy.read(small_tile_data()["input"])
    x, y = np.asarray(las.x), np.asarray(las.y)
    qx, my = np.quantile(x, [0.25, 0.5, 0.75]), np.median(y)
    col, row = np.searchsorted(qx, x, side="right"), (y >= my).astype(int)
    folder.mkdir()
    names = []
    for i in range(4):
        for j in range(2):
            k = (col == i) & (row == j)
            names.append(f"sub_{i}{j}.laz")
            xyz = np.column_stack([x[k], y[k], np.asarray(las.z)[k]])
            write_points(folder / names[-1], xyz, classification=las.classification[k])
    return names


def _done(out: Path) -> list[str]:
    try:
        tiles = json.loads((out / NAME).read_text())["tiles"]
    except (OSError, ValueError, KeyError):
        return []
    return sorted(k for k, v in tiles.items() if v["status"] == "done")


def _kill_half_way(inp: Path, out: Path, half: int, limit: float = 120.0) -> list[str]:
    """Start ``railseg segment inp out``, SIGKILL it once ``half`` tiles are recorded."""
    cmd = [sys.executable, "-m", "railseg", "segment", str(inp), str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    t0 = time.monotonic()
    try:
        while len(_done(out)) < half and proc.poll() is None:
            assert time.monotonic() - t0 < limit, "the run never got half-way"
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()
    proc.stderr.close()
    return _done(out)


def test_a_run_killed_half_way_resumes_to_the_same_bytes(tmp_path, capsys):
    names = _cut8(tmp_path / "in")
    ref, out = tmp_path / "ref", tmp_path / "out"
    assert _run(["segment", tmp_path / "in", ref, "--no-progress"]) == 0
    done = _kill_half_way(tmp_path / "in", out, len(names) // 2)
    assert len(names) // 2 <= len(done) < len(names)
    for p in out.iterdir():  # no partial output: every file under a final name is whole
        if p.suffix == ".laz" and not is_temp_name(p.name):
            assert p.read_bytes() == (ref / p.name).read_bytes(), p.name
    before = {n: (out / n).stat().st_mtime_ns for n in done}
    capsys.readouterr()
    assert _run(["segment", tmp_path / "in", out, "--no-progress"]) == 0
    err = capsys.readouterr().err
    row = re.search(r"up to date \(skipped\)\s*│\s*(\d+)", err)
    assert row is not None and int(row.group(1)) == len(done), err
    assert before == {n: (out / n).stat().st_mtime_ns for n in done}  # not redone
    assert sorted(p.name for p in out.iterdir()) == sorted([NAME, *names])  # no temporaries
    for n in names:
        assert (out / n).read_bytes() == (ref / n).read_bytes(), n
    assert _done(out) == sorted(names)


def test_manifest_saves_at_most_a_share_of_the_time_and_flush_writes_the_rest(tmp_path):
    """Every record is saved while saving is cheap; once saves cost more than SAVE_SHARE of
    the time, records wait for the next save, and flush writes them."""
    from railseg.survey.manifest import Entry, Manifest

    def entry(k: int) -> Entry:
        return Entry(f"/in/t{k}.laz", str(tmp_path / f"t{k}.laz"), 1, 1, "s", "m", "done")

    def saved() -> set:
        return set(json.loads((tmp_path / NAME).read_text())["tiles"])

    m = Manifest(tmp_path)
    m.record(entry(0))
    assert saved() == {"t0.laz"} and m.pending == 0
    m._due = time.perf_counter() + 60  # as after a slow save
    m.record(entry(1))
    m.record(entry(2))
    assert saved() == {"t0.laz"} and m.pending == 2
    m.flush()
    assert saved() == {"t0.laz", "t1.laz", "t2.laz"} and m.pending == 0
    loaded = Manifest.load(tmp_path)
    assert loaded.entries == m.entries
    m.entries["t1.laz"].error = 'a "quoted"\nerror'
    m.record(m.entries["t1.laz"])
    m.flush()
    assert Manifest.load(tmp_path).entries["t1.laz"].error == 'a "quoted"\nerror'
