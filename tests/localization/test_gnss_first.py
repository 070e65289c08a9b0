"""``railseg replay --gnss first|all [--start LAT,LON]``: the first fix only, a start by hand,
and bad input as one line with exit 2."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from cliruns import run_cli
from loc_trips import make_trip

from railseg.localization.frame import read_frame

CONFIG = "localization:\n  odometry:\n    deskew: false\n  filter:\n    particles: 200\n"


@pytest.fixture(scope="module")
def trip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_trip(tmp_path_factory.mktemp("gf") / "trip", scans=25)


@pytest.fixture(scope="module")
def config(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cfg") / "loc.yaml"
    path.write_text(CONFIG)
    return path


def _replay(trip: Path, out: Path, config: Path, *extra: object) -> int:
    args = ["replay", trip, "--out", out, "--landmarks", "classical", "--no-progress"]
    return run_cli([*args, "-c", config, *extra])


def _latlon(trip: Path, xy: tuple[float, float]) -> str:
    lon, lat = read_frame(trip / "frame.json").to_wgs84(np.array([xy]))
    return f"{lat[0]:.9f},{lon[0]:.9f}"


def _one_error(capsys: pytest.CaptureFixture, *words: str) -> str:
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("error:"), err
    assert all(w in err[0] for w in words), err[0]
    return err[0]


def test_first_gives_the_filter_one_fix(trip: Path, config: Path, tmp_path: Path, capsys) -> None:
    assert _replay(trip, tmp_path / "all", config) == 0  # --gnss all: the default
    assert _replay(trip, tmp_path / "first", config, "--gnss", "first") == 0
    text = capsys.readouterr().out
    assert re.search(r"GNSS given +│ +all", text) and re.search(r"GNSS given +│ +first", text)
    assert "started from" in text and "first good fix" in text
    m_all, m_first = (
        json.loads((tmp_path / n / "metrics.json").read_text()) for n in ("all", "first")
    )
    assert m_all["gnss"] == "all" and m_all["counts"]["gnss_fixes_given"] == 3
    assert m_first["gnss"] == "first" and m_first["counts"]["gnss_fixes_given"] == 1
    assert m_first["start"]["from"] == m_all["start"]["from"] == "first good fix"
    est = [(tmp_path / n / "estimate.tum").read_bytes() for n in ("all", "first")]
    assert est[0] != est[1]  # the later fixes moved the filter
    assert m_first["on_correct_track"] == 1.0 and m_first["ate_along"]["rmse"] < 1.0


def test_a_wrong_first_fix_is_corrected_by_later_fixes_or_by_the_poles(
    tmp_path: Path, config: Path
) -> None:
    """A first fix 14 m ahead: --gnss all follows the later fixes back; --gnss first comes back
    by the poles it sees (the particles start within 15 m of the fix, weighed by it down to
    ``filter.start_floor``). With the motion noise of the refined odometry (0.02 m + 2 % a scan)
    the poles take it back within 0.5 m in 25 scans and 0.4 m in 40."""
    trip = make_trip(tmp_path / "trip", scans=40, gnss_offset=(14.0, 0.0))
    for mode in ("all", "first"):
        assert _replay(trip, tmp_path / mode, config, "--gnss", mode) == 0
        est = np.loadtxt(tmp_path / mode / "estimate.tum")[:, 1]
        gt = np.loadtxt(tmp_path / mode / "groundtruth.tum")[:, 1]
        assert abs(est[-1] - gt[-1]) < 0.5, mode


def test_start_by_hand_on_a_trip_without_gnss(trip: Path, config: Path, tmp_path: Path) -> None:
    bare = tmp_path / "bare"
    shutil.copytree(trip, bare)
    (bare / "gnss.csv").unlink()
    start = _latlon(bare, (2.5, 0.0))  # the train's first position
    assert _replay(bare, tmp_path / "out", config, "--gnss", "first", "--start", start) == 0
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert m["gnss"] == "first" and m["counts"]["gnss_fixes_given"] == 0
    assert m["start"]["from"] == "--start" and m["start"]["std_m"] == 10.0
    assert np.allclose(m["start"]["xy"], [2.5, 0.0], atol=1e-3)
    assert m["truth"] == "poses.txt" and m["on_correct_track"] == 1.0
    est = np.loadtxt(tmp_path / "out" / "estimate.tum")
    assert np.isfinite(est).all() and (est[:, 3] == 0).all()  # no GNSS altitude: the origin's


def test_start_overrides_the_first_fix(trip: Path, config: Path, tmp_path: Path) -> None:
    start = _latlon(trip, (2.5, 0.0))
    assert _replay(trip, tmp_path / "out", config, "--gnss", "first", "--start", start) == 0
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert m["start"]["from"] == "--start" and m["counts"]["gnss_fixes_given"] == 0


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--gnss", "sometimes"], ["--gnss", "use all or first"]),
        (["--gnss", "first", "--start", "60.1"], ["--start", "LAT,LON"]),
        (["--gnss", "first", "--start", "north,east"], ["--start", "LAT,LON"]),
        (["--gnss", "first", "--start", "1,2,3"], ["--start", "LAT,LON"]),
        (["--gnss", "first", "--start", "91,10"], ["--start", "latitude"]),
        (["--gnss", "first", "--start", "0,0"], ["--start", "outside the map"]),
        (["--start", "0,0"], ["--start", "outside the map"]),  # --gnss all too
    ],
)
def test_bad_gnss_or_start_is_one_line(trip: Path, config: Path, tmp_path: Path, capsys,
                                       extra: list[str], words: list[str]) -> None:  # fmt: skip
    assert _replay(trip, tmp_path / "out", config, *extra) == 2
    _one_error(capsys, *words)
    assert not (tmp_path / "out").exists()


def test_a_start_off_the_track_is_one_line(trip: Path, config: Path, tmp_path: Path, capsys):
    start = _latlon(trip, (835.0, 40.0))  # within the map's extent, 57 m from the rails' end
    assert _replay(trip, tmp_path / "out", config, "--gnss", "first", "--start", start) == 2
    _one_error(capsys, "--start", "no rail within 50 m")


def test_a_first_fix_off_the_track_is_one_line(tmp_path: Path, config: Path, capsys) -> None:
    """Beyond railmap.near_m (50 m) of every rail a first fix is refused; within it the
    particles start on the rails nearest to it (docs/localization.md)."""
    trip = make_trip(tmp_path / "trip", scans=25, gnss_offset=(0.0, 60.0))
    for mode in ("all", "first"):
        assert _replay(trip, tmp_path / "out", config, "--gnss", mode) == 2
        _one_error(capsys, "no rail within 50 m")


def test_a_trip_without_gnss(trip: Path, config: Path, tmp_path: Path, capsys) -> None:
    bare = tmp_path / "bare"
    shutil.copytree(trip, bare)
    (bare / "gnss.csv").unlink()
    assert _replay(bare, tmp_path / "out", config, "--gnss", "first") == 2
    _one_error(capsys, "gnss.csv", "needs --start")
    assert _replay(bare, tmp_path / "out", config) == 2  # --gnss all
    _one_error(capsys, "gnss.csv", "--gnss first --start")
    (bare / "poses.txt").unlink()  # nothing to score against
    start = _latlon(bare, (2.5, 0.0))
    assert _replay(bare, tmp_path / "out", config, "--gnss", "first", "--start", start) == 2
    _one_error(capsys, "neither poses.txt nor gnss.csv")
    assert not (tmp_path / "out").exists()


def test_without_a_second_fix_the_start_speed_is_the_lidars(trip: Path) -> None:
    """A train at speed from the first scan: ICP needs a guess, and one fix gives no speed."""
    from railseg.localization.odometry import OdometryConfig
    from railseg.localization.replay_inputs import lidar_speed
    from railseg.localization.trip_io import read_trip

    t = read_trip(trip)
    assert abs(lidar_speed(t, OdometryConfig(), 0.1) - 25.0) < 1.0  # make_trip's 25 m/s
    still = make_trip(trip.parent / "still", scans=2, speed=0.0)
    assert lidar_speed(read_trip(still), OdometryConfig(), 0.1) == 0.0
