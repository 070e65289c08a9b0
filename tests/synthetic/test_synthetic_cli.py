"""``python -m synthetic``: one line and exit code 2 for bad input; used folders; signals."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pytest

from synthetic.cli import main

TINY = ["--size", "12", "--density", "2", "--no-progress"]
TINY_TRIP = ["--channels", "4", "--columns", "16", "--no-progress"]


def _one_error_line(capsys, *names: str) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err, err
    for name in names:
        assert name in err, err
    return err


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["als", "{tmp}/out", "--tiles", "0"], ["--tiles", "between 1 and 1000"]),
        (["als", "{tmp}/out", "--density", "-3"], ["--density"]),
        (["als", "{tmp}/out", "--density", "1e-9"], ["--density", "between 1 and 150"]),
        (["als", "{tmp}/out", "--seed", "-5"], ["--seed", "-5"]),
        (["als", "{tmp}/out", "--size", "1e9"], ["--size", "between 10 and 500 m"]),
        (["als", "{tmp}/out", "--size", "inf"], ["--size", "inf"]),
        (["als", "{tmp}/out", "--size", "nan"], ["--size", "nan"]),
        (["als", "{tmp}/out", "--tracks", "5"], ["--tracks"]),
        (["als", "{tmp}/out", "--gauge", "0.3"], ["--gauge", "between 0.6 and 2 m"]),
        (["als", "{tmp}/out", "--mast-designs", "wood"], ["--mast-designs", "concrete"]),
        (["als", "{tmp}/out", "--tiles", "2.5"], ["--tiles"]),
        (["als", "{file}", "--tiles", "1", "--size", "20"], ["not a folder"]),
        (["trip", "{tmp}/trip", "--duration", "-5"], ["--duration"]),
        (["trip", "{tmp}/trip", "--duration", "0.01"], ["--duration", "0.01"]),
        (["trip", "{tmp}/trip", "--duration", "0.05"], ["--duration", "scan period"]),
        (["trip", "{tmp}/trip", "--duration", "1e8"], ["--duration", "600 s"]),
        (["trip", "{tmp}/trip", "--rate-hz", "nan"], ["--rate-hz"]),
        (["trip", "{tmp}/trip", "--poles", "some"], ["--poles"]),
        (["preview", "{tmp}/missing.laz"], ["missing.laz"]),
        (["preview", "{file}", "--slab", "0"], ["--slab"]),
        (["bogus"], ["bogus"]),
        (["als"], ["outdir"]),
    ],
)
def test_bad_arguments(tmp_path, capsys, args, names):
    f = tmp_path / "afile"
    f.write_text("x")
    argv = [a.format(tmp=tmp_path, file=f) for a in args]
    assert main(argv) == 2
    _one_error_line(capsys, *names)
    assert f.read_text() == "x"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]  # nothing written


def test_help_and_no_arguments():
    for argv, code in ((["--help"], 0), (["als", "--help"], 0), (["trip", "--help"], 0), ([], 2)):
        r = subprocess.run([sys.executable, "-m", "synthetic", *argv], capture_output=True,
                           text=True, timeout=60)  # fmt: skip
        assert r.returncode == code, (argv, r.stderr)
        assert "Traceback" not in r.stderr and "Usage" in r.stdout


def test_als_refuses_a_used_folder_and_overwrite_clears_only_its_tiles(tmp_path, capsys):
    out = tmp_path / "als"
    assert main(["als", str(out), "--tiles", "2", "--seed", "1", *TINY]) == 0
    old = (out / "tile_001.laz").read_bytes()
    assert main(["als", str(out), "--seed", "2", *TINY]) == 2
    _one_error_line(capsys, str(out), "not empty", "--overwrite")
    assert (out / "tile_001.laz").read_bytes() == old  # refused: nothing touched
    (out / "notes.txt").write_text("mine")
    assert main(["als", str(out), "--seed", "2", "--overwrite", *TINY]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["notes.txt", "tile_000.json", "tile_000.laz", "tile_000_input.laz"]
    assert json.loads((out / "tile_000.json").read_text())["seed"] == 2


def test_trip_overwrite_leaves_no_scans_of_a_longer_trip(tmp_path):
    out = tmp_path / "trip"
    assert main(["trip", str(out), "--duration", "0.5", *TINY_TRIP]) == 0
    assert main(["trip", str(out), "--duration", "0.2", "--overwrite", *TINY_TRIP]) == 0
    times = (out / "times.txt").read_text().split()
    assert len(times) == 2 == len(list((out / "velodyne").iterdir()))
    assert len(list((out / "labels").iterdir())) == 2


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signals_stop_with_one_line(tmp_path, sig, code):
    argv = ["trip", str(tmp_path / "t"), "--duration", "600", "--no-progress"]
    p = subprocess.Popen([sys.executable, "-m", "synthetic", *argv], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 60
    while not (tmp_path / "t" / "velodyne").is_dir() and time.monotonic() < deadline:
        time.sleep(0.1)  # the folder appears once the handlers are in place, before the scene
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == code, err
    assert "Traceback" not in err and err.strip().startswith("interrupted by")
