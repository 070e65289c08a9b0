"""The command line: version, help, info, dump-config and one-line errors with exit code 2."""

import subprocess
import sys

import numpy as np
import pytest
import yaml
from lasfiles import RD, UTM, make_las

from railseg.config import Settings, dump_settings, load_settings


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


@pytest.mark.parametrize("origin", [RD, UTM], ids=["RD", "UTM"])
def test_info_prints_bounds_in_plain_metres(tmp_path, origin):
    path = tmp_path / "ok.laz"
    las = make_las(path, n=57, origin=origin)
    r = run("info", str(path))
    assert r.returncode == 0 and "57" in r.stdout
    assert "e+" not in r.stdout
    for value in (*las.header.mins, *las.header.maxs):
        assert f"{value:.3f}" in r.stdout


def test_dump_config_round_trips(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("io:\n  chunk_size: 1234\nclassical:\n  variant: seed\n")
    r = run("dump-config", "--config", str(cfg))
    assert r.returncode == 0
    dumped = tmp_path / "dumped.yaml"
    dumped.write_text(r.stdout)
    loaded = load_settings(dumped)
    assert loaded == load_settings(cfg)
    assert loaded.io.chunk_size == 1234 and loaded.classical.variant == "seed"
    assert yaml.safe_load(dump_settings(loaded)) == yaml.safe_load(r.stdout)
    assert load_settings(None) == Settings()


def test_dump_config_rejects_an_unknown_key(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("io:\n  chunk_sise: 1\n")
    r = run("dump-config", "--config", str(cfg))
    assert r.returncode == 2 and "chunk_sise" in r.stderr and "Traceback" not in r.stderr


def test_brackets_in_a_path_are_printed_literally(tmp_path):
    path = tmp_path / "[red]tile [bold].las"
    r = run("info", str(path))
    assert r.returncode == 2 and str(path) in r.stderr


def test_a_bad_method_is_refused_before_reading(tmp_path):
    d = tmp_path / "in"
    d.mkdir()
    for k in range(2):
        make_las(d / f"t{k}.las", n=20, seed=k)
    r = run("segment", str(d), str(tmp_path / "out"), "--method", "foo")
    assert r.returncode == 2 and "foo" in r.stderr and "tiles failed" not in r.stderr
    assert not (tmp_path / "out").exists()
    r = run("segment", str(d), str(tmp_path / "out"), "--variant", "fast")
    assert r.returncode == 2 and "fast" in r.stderr


def test_info_counts_classes(tmp_path):
    path = tmp_path / "c.las"
    las = make_las(path, n=100)
    r = run("info", str(path))
    codes, counts = np.unique(np.asarray(las.classification), return_counts=True)
    for c, n in zip(codes, counts, strict=True):
        assert f"{c}:{n}" in r.stdout
