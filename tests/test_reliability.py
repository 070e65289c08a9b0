"""What railseg promises about runs: interrupts, paths, fail-fast checks, no tracebacks.

Signals are sent to real subprocesses; everything else runs the CLI in-process.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import laspy
import pytest
from cliruns import run_cli as _run
from lasfiles import make_las


def _err_lines(capsys) -> list[str]:
    return [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]


@pytest.fixture
def tile_dir(small_tile, tmp_path) -> Path:
    d = tmp_path / "in"
    d.mkdir()
    for k in range(3):
        shutil.copy(small_tile["input"], d / f"t{k}.laz")
    return d


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_a_directory_run_with_its_exit_code(small_tile, tmp_path, sig, code):
    inp, out = tmp_path / "in", tmp_path / "out"
    inp.mkdir()
    for k in range(25):
        shutil.copy(small_tile["input"], inp / f"t{k:02d}.laz")
    cmd = [sys.executable, "-m", "railseg", "segment", str(inp), str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not any(out.glob("t*.laz")):
        time.sleep(0.02)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    line = [ln for ln in err.splitlines() if ln.startswith("interrupted")]
    assert len(line) == 1 and "of 25 tile(s)" in line[0] and "not written" in line[0]
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")], "a temporary file is left"
    written = sorted(out.glob("*.laz"))
    assert 1 <= len(written) < 25
    for p in written:
        assert len(laspy.read(p).points) == len(small_tile["xyz"])


def test_output_directory_that_is_a_file(tile_dir, tmp_path, capsys):
    out = tmp_path / "out"
    out.write_text("not a directory")
    assert _run(["segment", tile_dir, out, "--no-progress"]) == 2
    lines = _err_lines(capsys)
    assert len(lines) == 1 and str(out) in lines[0] and "existing file" in lines[0]
    assert out.read_text() == "not a directory"


def test_output_equal_to_the_input_is_refused_before_reading(small_tile, tmp_path, monkeypatch):
    src = tmp_path / "a.laz"
    shutil.copy(small_tile["input"], src)
    before = src.read_bytes()

    def boom(*a, **k):
        raise AssertionError("a tile was read before the paths were checked")

    monkeypatch.setattr("railseg.segment_tile.read_tile", boom)
    assert _run(["segment", src, src, "--no-progress"]) == 2
    assert _run(["segment", src, tmp_path, "--no-progress"]) == 2
    assert _run(["segment", tmp_path, tmp_path, "--no-progress"]) == 2
    assert src.read_bytes() == before


def test_a_trailing_slash_makes_a_directory(small_tile, tmp_path):
    out = str(tmp_path / "newdir") + os.sep
    assert _run(["segment", small_tile["input"], out, "--no-progress"]) == 0
    assert (tmp_path / "newdir").is_dir()
    assert (tmp_path / "newdir" / small_tile["input"].name).is_file()


def test_missing_output_folder_is_refused(small_tile, tmp_path, capsys):
    dst = tmp_path / "nope" / "out.laz"
    assert _run(["segment", small_tile["input"], dst, "--no-progress"]) == 2
    lines = _err_lines(capsys)
    assert len(lines) == 1 and "does not exist" in lines[0]


def test_a_target_that_is_a_directory_fails_that_tile_only(tile_dir, tmp_path, capsys):
    out = tmp_path / "out"
    (out / "t1.laz").mkdir(parents=True)
    assert _run(["segment", tile_dir, out, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "t1.laz" in err and "1 of 3 tiles failed" in err and "Traceback" not in err
    assert (out / "t0.laz").is_file() and (out / "t2.laz").is_file()
    assert (out / "t1.laz").is_dir()


def test_unwritable_output_directory(tile_dir, tmp_path, capsys, monkeypatch):
    out = tmp_path / "ro"
    out.mkdir()
    monkeypatch.setattr("railseg.survey.runplan._writable", lambda folder: False)
    assert _run(["segment", tile_dir, out, "--no-progress"]) == 2
    lines = _err_lines(capsys)
    assert len(lines) == 1 and str(out) in lines[0] and "permission denied" in lines[0]
    assert list(out.iterdir()) == []


def test_unexpected_os_errors_are_one_line(small_tile, tmp_path, capsys, monkeypatch):
    import errno

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "x.laz"))

    monkeypatch.setattr("railseg.segmentation.write_prediction", full)
    assert _run(["segment", small_tile["input"], tmp_path / "x.laz", "--no-progress"]) == 2
    lines = _err_lines(capsys)
    assert len(lines) == 1 and "no space left on device" in lines[0]


def test_a_file_named_like_markup_is_reported_literally(tmp_path, capsys):
    d = tmp_path / "in"
    d.mkdir()
    bad = d / "[bold]b[red].las"
    bad.write_bytes(b"LASF" + b"\0" * 50)
    make_las(d / "a.las", n=30)
    assert _run(["segment", d, tmp_path / "out", "--no-progress"]) == 2
    assert "[bold]b[red].las" in capsys.readouterr().err


def test_copc_input_is_written_as_plain_laz(tmp_path, capsys):
    src = Path(__file__).parent / "data" / "simple.copc.laz"
    out = tmp_path / "out"
    assert _run(["segment", src, str(out) + "/", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "simple.copc.laz -> simple.laz" in err
    written = laspy.read(out / "simple.laz")
    original = laspy.read(src)
    assert len(written.points) == len(original.points)
    assert (written.X == original.X).all() and (written.Z == original.Z).all()
    assert _run(["segment", src, tmp_path / "x.copc.laz", "--no-progress"]) == 2
    assert "cannot write COPC" in capsys.readouterr().err


def test_stale_temps_of_a_killed_run_are_removed_and_reported(small_tile, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    stale = out / ".t0.laz.railseg-abc123.tmp"
    stale.write_bytes(b"half a file")
    keep = out / ".other-hidden-file"
    keep.write_text("not ours")
    assert _run(["segment", small_tile["input"], out, "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert not stale.exists() and keep.exists()
    assert "removed 1 stale temporary file" in err and stale.name in err


def test_evaluate_refuses_what_would_fool_it(small_tile, tmp_path, capsys):
    pred, truth = tmp_path / "pred", tmp_path / "truth"
    pred.mkdir()
    truth.mkdir()
    shutil.copy(small_tile["truth"], truth / "tile_000.laz")
    shutil.copy(small_tile["truth"], pred / "tile_000.laz")
    shutil.copy(small_tile["truth"], pred / "tile_001.laz")  # no truth for this one
    assert _run(["evaluate", pred, truth]) == 2
    assert "tile_001" in capsys.readouterr().err
    assert _run(["evaluate", pred, truth, "--allow-missing"]) == 0
    capsys.readouterr()
    md = tmp_path / "nope" / "iou.md"
    assert _run(["evaluate", pred, truth, "--allow-missing", "--markdown", md]) == 2
    lines = _err_lines(capsys)
    assert len(lines) == 1 and str(md.parent) in lines[0]


def test_two_inputs_with_one_output_name_are_refused(tmp_path, capsys):
    d = tmp_path / "in"
    d.mkdir()
    shutil.copy(Path(__file__).parent / "data" / "simple.copc.laz", d / "simple.copc.laz")
    make_las(d / "simple.laz", n=20)
    assert _run(["segment", d, tmp_path / "out", "--no-progress"]) == 2
    lines = _err_lines(capsys)
    assert len(lines) == 1 and "simple.copc.laz" in lines[0] and "simple.laz" in lines[0]
