"""File and directory runs of the classical segmenter, including bad input (exit code 2)."""

from __future__ import annotations

import shutil

import laspy
import numpy as np
import pytest
from lasfiles import make_las

from railseg import classes
from railseg.cli import main


def _run(args: list[str]) -> int:
    with pytest.raises(SystemExit) as info:
        main(args)
    return info.value.code


def _nan_file(path):
    make_las(path, n=200)
    raw = bytearray(path.read_bytes())
    raw[131:139] = np.float64(np.nan).tobytes()  # x scale factor: coordinates are NaN
    path.write_bytes(bytes(raw))


def test_file_run_writes_labels_and_probabilities(small_tile, tmp_path, capsys):
    out = tmp_path / "pred.laz"
    main(["segment", str(small_tile["input"]), str(out), "--no-progress"])
    las = laspy.read(out)
    assert len(las.points) == len(small_tile["codes"])
    assert (np.asarray(las.classification) == 10).sum() > 0.8 * (small_tile["codes"] == 10).sum()
    for name in ("prob_rail", "prob_other", "entropy"):
        assert name in las.point_format.extra_dimension_names
    main(["evaluate", str(out), str(small_tile["truth"])])
    assert "rail" in capsys.readouterr().out


def test_seed_variant_runs(small_tile, tmp_path):
    out = tmp_path / "seed.las"
    main(["segment", str(small_tile["input"]), str(out), "--variant", "seed", "--no-progress"])
    assert len(laspy.read(out).points) == len(small_tile["codes"])


def test_no_railway_gives_other_and_a_warning(no_railway_tile, tmp_path, capsys):
    out = tmp_path / "flat.laz"
    main(["segment", str(no_railway_tile), str(out), "--no-progress"])
    assert "no railway" in capsys.readouterr().err
    codes = np.asarray(laspy.read(out).classification)
    assert not np.isin(codes, classes.RAILWAY_CODES).any()


@pytest.mark.parametrize("case", ["empty", "nan", "corrupt", "missing"])
def test_bad_file_is_one_line_and_exit_2(tmp_path, capsys, case):
    path = tmp_path / "bad.las"
    if case == "empty":
        make_las(path, n=0)
    elif case == "nan":
        _nan_file(path)
    elif case == "corrupt":  # a LAZ cut in half
        path = tmp_path / "bad.laz"
        make_las(path, n=3000)
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    assert _run(["segment", str(path), str(tmp_path / "out.las"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and path.name in err and "Traceback" not in err


def test_directory_run_skips_the_bad_tile(small_tile, no_railway_tile, tmp_path, capsys):
    inp = tmp_path / "in"
    inp.mkdir()
    shutil.copy(small_tile["input"], inp / "a.laz")
    shutil.copy(no_railway_tile, inp / "c.laz")
    _nan_file(inp / "b.las")
    out = tmp_path / "out"
    assert _run(["segment", str(inp), str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "b.las" in err and "1 of 3 tiles failed" in err
    assert sorted(p.name for p in out.glob("*.la[sz]")) == ["a.laz", "c.laz"]


def test_evaluate_bad_input_exit_2(small_tile, tmp_path):
    make_las(tmp_path / "x.las", n=10)
    assert _run(["evaluate", str(tmp_path / "x.las"), str(small_tile["truth"])]) == 2
