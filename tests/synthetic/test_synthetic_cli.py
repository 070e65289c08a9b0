"""``python -m synthetic``: bad arguments and paths give one line and exit code 2."""

import subprocess
import sys

import pytest


@pytest.mark.parametrize(
    "args",
    [
        ["als", "{tmp}/out", "--tiles", "0"],
        ["als", "{tmp}/out", "--density", "-3"],
        ["als", "{file}", "--tiles", "1", "--size", "20"],
        ["trip", "{tmp}/trip", "--duration", "-5"],
        ["preview", "{tmp}/missing.laz"],
        ["bogus"],
    ],
)
def test_bad_arguments(tmp_path, args):
    f = tmp_path / "afile"
    f.write_text("x")
    argv = [a.format(tmp=tmp_path, file=f) for a in args]
    r = subprocess.run(
        [sys.executable, "-m", "synthetic", *argv], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert f.read_text() == "x"
