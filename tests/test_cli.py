"""The command line: version, help and one-line errors with exit code 2."""

import subprocess
import sys

import pytest
from lasfiles import make_las


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "railseg", *args], capture_output=True, text=True, timeout=120
    )


def test_version_and_help():
    r = run("--version")
    assert r.returncode == 0 and r.stdout.startswith("railseg ")
    r = run("--help")
    assert r.returncode == 0 and "info" in r.stdout


@pytest.mark.parametrize("content", [None, b"garbage" * 40])
def test_bad_file_is_one_line_exit_2(tmp_path, content):
    path = tmp_path / "bad.las"
    if content is not None:
        path.write_bytes(content)
    r = run("info", str(path))
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and str(path) in lines[0]


def test_info_reads_a_file(tmp_path):
    path = tmp_path / "ok.laz"
    make_las(path, n=50)
    r = run("info", str(path))
    assert r.returncode == 0 and "50" in r.stdout


def test_dump_config_round_trips(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("io:\n  chunk_size: 1234\n")
    r = run("dump-config", "--config", str(cfg))
    assert r.returncode == 0 and "chunk_size: 1234" in r.stdout
    cfg.write_text("io:\n  chunk_sise: 1\n")
    r = run("dump-config", "--config", str(cfg))
    assert r.returncode == 2 and "chunk_sise" in r.stderr
