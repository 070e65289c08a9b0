"""The trip commands of ``railseg``: build-landmarks (and bad input as one line)."""

from __future__ import annotations

import pytest
from cliruns import run_cli as _run


@pytest.fixture(scope="module")
def trip(tmp_path_factory):
    from synthetic.trip import generate_trip

    out = tmp_path_factory.mktemp("trip")
    return generate_trip(out, seed=31, duration=1.5, progress=False, columns=512)


def test_build_landmarks_writes_a_map_and_compares_it(trip, tmp_path, capsys):
    out = tmp_path / "poles.osm"
    assert _run(["build-landmarks", trip, out]) == 0
    text = capsys.readouterr().out
    assert out.is_file() and "power" in out.read_text()
    assert "poles mapped" in text and "matched / missing / spurious" in text


def test_build_landmarks_bad_input(trip, tmp_path, capsys):
    assert _run(["build-landmarks", trip, tmp_path / "p.csv", "--source", "radar"]) == 2
    assert _run(["build-landmarks", tmp_path / "nothing", tmp_path / "p.csv"]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 2 and all(ln.startswith("error:") for ln in err)


def test_segment_scans_writes_one_label_file_per_scan(trip, tmp_path, capsys):
    import numpy as np

    out = tmp_path / "labels"
    assert _run(["segment-scans", trip, out]) == 0
    scans = sorted((trip / "velodyne").glob("*.bin"))
    labels = sorted(out.glob("*.label"))
    assert [p.stem for p in labels] == [p.stem for p in scans]
    for scan, lab in zip(scans, labels, strict=True):
        got = np.fromfile(lab, np.uint32)
        assert len(got) == len(np.fromfile(scan, np.float32)) // 4
        assert set(np.unique(got & 0xFFFF)) <= {1, 15}
        assert ((got >> 16) > 0).sum() == ((got & 0xFFFF) == 15).sum()
    assert "pole instance" in capsys.readouterr().err


def test_segment_scans_refuses_a_bad_scan(tmp_path, capsys):
    (tmp_path / "t" / "velodyne").mkdir(parents=True)
    (tmp_path / "t" / "velodyne" / "000000.bin").write_bytes(b"\0" * 18)
    assert _run(["segment-scans", tmp_path / "t", tmp_path / "o"]) == 2
    assert "multiple of 16" in capsys.readouterr().err


def test_replay_command_writes_the_trajectory_and_metrics(tmp_path, capsys):
    from loc_trips import make_trip

    trip = make_trip(tmp_path / "trip")
    out = tmp_path / "result"
    assert _run(["replay", trip, "--out", out, "--no-progress"]) == 0
    for name in ("estimate.tum", "groundtruth.tum", "metrics.json"):
        assert (out / name).is_file(), name
    assert _run(["replay", trip, "--out", out, "--landmarks", "lidar"]) == 2


@pytest.mark.parametrize("body", ["", "0,nan,nan,nan,nan\n"])
def test_a_gnss_file_without_any_fix_is_one_line_and_exit_2(tmp_path, capsys, body):
    from loc_trips import make_trip

    trip = make_trip(tmp_path / "trip", scans=3)
    (trip / "gnss.csv").write_text("t,lat,lon,alt,std_m\n" + body)
    assert _run(["replay", trip, "--out", tmp_path / "r", "--no-progress"]) == 2
    assert _run(["build-landmarks", trip, tmp_path / "p.csv", "--source", "gnss"]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 2 and all("gnss.csv: no GNSS fix at all" in ln for ln in err)


def test_the_shipped_localization_yaml_loads_and_holds_the_defaults():
    from pathlib import Path

    from railseg.config import load_settings
    from railseg.localization.config import LocalizationConfig

    path = Path(__file__).resolve().parents[2] / "configs" / "localization.yaml"
    assert load_settings(path).localization == LocalizationConfig()  # --config takes it
