"""Replay of a trip folder: files, metrics, determinism, truth from GNSS, bad input, evo."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from loc_trips import hand_trip_config, make_trip

from railseg.errors import InputError
from railseg.localization.replay import replay
from railseg.localization.trajectory import read_tum, trajectory_metrics
from railseg.localization.trip_io import read_trip


@pytest.fixture(scope="module")
def trip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_trip(tmp_path_factory.mktemp("hm") / "trip", scans=12)


@pytest.fixture(scope="module")
def result(trip: Path, tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("out")
    return replay(trip, out, cfg=hand_trip_config(), seed=1, progress=False), out


def test_replay_writes_and_scores(result) -> None:
    res, out = result
    for name in ("estimate.tum", "groundtruth.tum", "metrics.json", "replay.png", "confidence.csv"):
        assert (out / name).stat().st_size > 0
    t, xyz, _ = read_tum(out / "estimate.tum")
    assert len(t) == 12 and np.allclose(t, 0.1 * np.arange(1, 13), atol=1e-6)
    m = res.metrics
    assert m["truth"] == "poses.txt"
    assert set(m["ate_along"]) == {"rmse", "mean", "median", "std"}
    assert m["ate_along"]["rmse"] < 1.0 and m["on_correct_track"] == 1.0
    assert m["real_time_factor"] > 0 and m["counts"]["scans"] == 12


def test_same_seed_same_trajectory_bit_for_bit(trip: Path, result, tmp_path: Path) -> None:
    _, out = result
    replay(trip, tmp_path, cfg=hand_trip_config(), seed=1, progress=False)
    assert (tmp_path / "estimate.tum").read_bytes() == (out / "estimate.tum").read_bytes()


@pytest.mark.parametrize("landmarks", ["classical", "net"])
def test_poles_beside_odometry_give_the_same_trajectory(trip: Path, tmp_path: Path,
                                                         landmarks: str) -> None:  # fmt: skip
    """Detection in a thread beside ICP (the default) changes wall time only."""
    files = []
    for beside in (True, False):
        cfg = hand_trip_config()
        cfg.landmarks.beside_odometry = beside
        out = tmp_path / str(beside)
        res = replay(trip, out, landmarks=landmarks, cfg=cfg, seed=1, progress=False)
        assert res.metrics["counts"]["scans"] == 12
        files.append((out / "estimate.tum").read_bytes())
    assert files[0] == files[1]


def test_no_poses_no_labels_truth_from_gnss_and_empty_scans(trip: Path, tmp_path: Path) -> None:
    t2 = tmp_path / "trip"
    shutil.copytree(trip, t2)
    (t2 / "poses.txt").unlink()
    (t2 / "velodyne" / "000005.bin").write_bytes(b"")  # a zero-point scan is allowed
    res = replay(t2, tmp_path / "out", cfg=hand_trip_config(), seed=1, progress=False)
    assert res.metrics["truth"] == "gnss matched to the map"
    assert res.metrics["counts"]["empty_scans"] == 1
    assert res.metrics["ate_along"]["rmse"] < 3.0


def _broken(trip: Path, tmp: Path, how: str) -> Path:
    t2 = tmp / how
    shutil.copytree(trip, t2)
    if how == "size":
        (t2 / "velodyne" / "000003.bin").write_bytes(b"\0" * 20)
    elif how == "count":
        (t2 / "times.txt").write_text("\n".join((t2 / "times.txt").read_text().split()[:-1]))
    elif how == "order":
        t = (t2 / "times.txt").read_text().split()
        t[4], t[5] = t[5], t[4]
        (t2 / "times.txt").write_text("\n".join(t))
    elif how == "nofix":
        (t2 / "gnss.csv").write_text("t,lat,lon,alt,std_m\n")
    elif how == "crs":
        (t2 / "frame.json").write_text('{"crs": "EPSG:999999", "origin": [0, 0, 0]}')
    elif how == "emptymap":
        (t2 / "map.osm").write_text("")
    elif how == "norail":
        (t2 / "map.osm").write_text("<?xml version='1.0'?><osm version=\"0.6\"></osm>")
    return t2


@pytest.mark.parametrize(
    ("how", "match"),
    [("size", "not a multiple of 16"), ("count", "11 times for 12 scans"),
     ("order", "not strictly increasing"), ("nofix", "no GNSS fix"), ("crs", "unknown CRS"),
     ("emptymap", "map is empty"), ("norail", "rail")],
)  # fmt: skip
def test_bad_input_is_one_line(trip: Path, tmp_path: Path, how: str, match: str) -> None:
    t2 = _broken(trip, tmp_path, how)
    with pytest.raises(InputError, match=match) as exc:
        replay(t2, tmp_path / "out", cfg=hand_trip_config(), progress=False)
    assert "\n" not in str(exc.value)


def test_fixes_far_from_the_map_blame_gnss_csv(trip: Path, tmp_path: Path) -> None:
    t2 = make_trip(tmp_path / "far", scans=3, gnss_offset=(0.0, 400.0))
    with pytest.raises(InputError, match="gnss.csv: the GNSS fixes lie outside the map"):
        replay(t2, tmp_path / "out", cfg=hand_trip_config(), progress=False)
    assert not (tmp_path / "out").exists()


def test_read_trip_indexes_the_folder(trip: Path) -> None:
    tr = read_trip(trip)
    assert len(tr) == 12 and tr.poses.shape == (12, 4, 4) and len(tr.gnss.t) == 2
    assert tr.scan(0).shape[1] == 4 and tr.empty_scans() == 0


def test_evo_ape_equals_ours(result) -> None:
    evo_file = pytest.importorskip("evo.tools.file_interface")
    from evo.core import metrics, sync

    _, out = result
    ref = evo_file.read_tum_trajectory_file(str(out / "groundtruth.tum"))
    est = evo_file.read_tum_trajectory_file(str(out / "estimate.tum"))
    ref, est = sync.associate_trajectories(ref, est)
    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((ref, est))
    _, gxyz, gyaw = read_tum(out / "groundtruth.tum")
    _, exyz, _ = read_tum(out / "estimate.tum")
    ours = trajectory_metrics(exyz, gxyz, gyaw)["ate_3d"]
    assert ape.get_statistic(metrics.StatisticsType.rmse) == pytest.approx(ours["rmse"], abs=1e-9)
    assert ape.get_statistic(metrics.StatisticsType.mean) == pytest.approx(ours["mean"], abs=1e-9)
    assert ape.get_statistic(metrics.StatisticsType.median) == pytest.approx(
        ours["median"], abs=1e-9
    )
