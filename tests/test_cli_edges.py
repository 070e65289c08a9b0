"""Small things a careful user meets: the option's own wording for a NaN, a plain number in a
message, no empty output folder after a failed run, and no output folder inside the input."""

from __future__ import annotations

import shutil

import pytest
from cliruns import run_cli


@pytest.mark.parametrize("value", ["nan", "inf", "-1", "600"])
def test_buffer_outside_its_range_says_what_is_allowed(tmp_path, capsys, value):
    assert run_cli(["segment", tmp_path, tmp_path / "out/", "--buffer", value]) == 2
    err = capsys.readouterr().err
    assert f"must be a number of metres from 0 to 500 (got {value.lstrip('+')}" in err
    assert "less than or equal" not in err


def test_a_failed_directory_run_leaves_no_empty_output_folder(tmp_path, no_railway_tile):
    tiles = tmp_path / "tiles"
    tiles.mkdir()
    shutil.copy(no_railway_tile, tiles / "a.laz")
    out = tmp_path / "new" / "out"
    code = run_cli(["segment", tiles, f"{out}/", "--scheduler", "tcp://127.0.0.1:1"])
    assert code == 2 and not out.exists()


def test_an_output_folder_inside_the_input_folder_is_refused(tmp_path, no_railway_tile, capsys):
    tiles = tmp_path / "tiles"
    tiles.mkdir()
    shutil.copy(no_railway_tile, tiles / "a.laz")
    assert run_cli(["segment", tiles, f"{tiles / 'pred'}/", "--no-progress"]) == 2
    assert "lies inside the input" in capsys.readouterr().err
    assert sorted(p.name for p in tiles.iterdir()) == ["a.laz"]


def test_a_signal_during_shutdown_cannot_kill_a_finished_command():
    """Interpreter finalization resets Python's handlers to the default, so a signal there
    killed a finished replay (rc -2, no line); the console script ignores them by then. Here
    the signals come from an object torn down with the script's globals."""
    import subprocess
    import sys

    code = (
        "import os, signal, sys\n"
        "class Late:\n"
        "    def __del__(self):\n"
        "        os.kill(os.getpid(), signal.SIGINT)\n"
        "        os.kill(os.getpid(), signal.SIGTERM)\n"
        "late = Late()\n"
        "sys.argv = ['railseg', 'dump-config']\n"
        "from railseg.__main__ import run\n"
        "run()\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stderr == "", (done.returncode, done.stderr)
    assert "classical:" in done.stdout  # the command's own output came first
