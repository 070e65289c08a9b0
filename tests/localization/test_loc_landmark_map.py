"""The landmark map: a mapping run clustered into poles, OSM/CSV output, errors against truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from railseg.errors import InputError
from railseg.localization.config import LocalizationConfig
from railseg.localization.frame import read_frame
from railseg.localization.landmark_map import (
    LandmarkMapConfig,
    cluster_detections,
    compare_landmarks,
    compare_to_trip,
    read_landmarks,
    truth_masts,
    write_landmarks,
)
from railseg.localization.landmark_trip import build_landmarks
from railseg.localization.trip_io import read_poses
from synthetic.trip import generate_trip


@pytest.fixture(scope="module")
def trip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("trip")
    return generate_trip(out, seed=31, duration=1.5, progress=False, columns=512)


def _near_path(trip: Path, reach: float) -> np.ndarray:
    """Truth masts within ``reach`` of the sensor path."""
    truth, p = truth_masts(trip), read_poses(trip / "poses.txt")
    return truth[cKDTree(p[:, :2, 3]).query(truth)[0] < reach]


def test_compare_counts_matches_missing_and_spurious() -> None:
    truth = np.array([[0.0, 0.0], [50.0, 0.0], [100.0, 0.0], [150.0, 0.0]])
    got = np.array([[0.1, 0.0], [50.0, 0.3], [100.0, 5.0], [0.0, 0.2], [300.0, 3.0]])
    r = compare_landmarks(got, truth, 1.0)
    assert (r["map"], r["truth"], r["matched"], r["missing"], r["spurious"]) == (5, 4, 2, 2, 3)
    assert r["max_m"] == pytest.approx(0.3) and r["mean_m"] == pytest.approx(0.2)
    none = compare_landmarks(np.zeros((0, 2)), truth, 1.0)
    assert none["missing"] == 4 and np.isnan(none["rmse_m"])


def test_clusters_need_hits_from_distinct_scans() -> None:
    rng = np.random.default_rng(0)
    a = rng.normal([10.0, 5.0], 0.05, (6, 2))
    b = rng.normal([60.0, -5.0], 0.05, (2, 2))  # seen twice only
    xy, scan = np.vstack([a, b]), np.array([0, 1, 2, 3, 4, 5, 6, 7])
    marks = cluster_detections(xy, scan, 0.8, 3)
    assert len(marks.xy) == 1 and marks.hits[0] == 6
    assert np.linalg.norm(marks.xy[0] - [10, 5]) < 0.1
    same = cluster_detections(a, np.zeros(6, int), 0.8, 3)  # six hits in one scan: one hit
    assert len(same.xy) == 0


def test_a_perfect_detector_maps_the_masts(trip: Path) -> None:
    """A detector that returns the truth masts in the sensor frame: the map comes back."""
    poses, truth = read_poses(trip / "poses.txt"), truth_masts(trip)
    calls = iter(range(len(poses)))

    def detector(scan: np.ndarray) -> np.ndarray:
        p = poses[next(calls)]
        local = (truth - p[:2, 3]) @ p[:2, :2]  # R^T (x - t): world to sensor
        ahead = (local[:, 0] > 0) & (np.hypot(*local.T) < 40)
        return local[ahead]

    cfg = LocalizationConfig(landmark_map=LandmarkMapConfig(deskew=False))
    marks = build_landmarks(trip, None, "truth", detector, cfg)
    r = compare_landmarks(marks.xy, truth, 0.5)
    assert r["matched"] == len(marks.xy) >= 2 and r["max_m"] < 1e-4


def test_classical_mapping_run_places_poles_on_masts(trip: Path, tmp_path: Path) -> None:
    frame = read_frame(trip / "frame.json")
    marks = build_landmarks(trip, tmp_path / "poles.osm", "truth")
    truth = _near_path(trip, 30.0)
    r = compare_landmarks(marks.xy, truth, 1.5)
    assert r["matched"] >= 2 and r["median_m"] < 0.3, r  # deskewed: no along-track smear
    raw = build_landmarks(trip, None, "truth", cfg=LocalizationConfig(
        landmark_map=LandmarkMapConfig(deskew=False)))  # fmt: skip
    skewed = compare_landmarks(raw.xy, truth, 3.0)
    assert skewed["median_m"] > r["median_m"]
    back = read_landmarks(tmp_path / "poles.osm", frame)  # OSM nodes power=catenary_mast
    assert np.allclose(back, marks.xy, atol=0.02)  # OSM keeps 1e-7 degrees


def test_csv_and_osm_round_trip(trip: Path, tmp_path: Path) -> None:
    frame = read_frame(trip / "frame.json")
    xy = np.array([[12.3456, -7.5], [100.0, 250.25]])
    write_landmarks(tmp_path / "p.csv", xy, frame)
    assert np.allclose(read_landmarks(tmp_path / "p.csv", frame), xy, atol=1e-4)
    write_landmarks(tmp_path / "p.osm", xy, frame)
    assert np.allclose(read_landmarks(tmp_path / "p.osm", frame), xy, atol=0.02)
    lon, lat = frame.to_wgs84(xy)
    rows = "".join(f"{a:.9f},{b:.9f}\n" for a, b in zip(lon, lat, strict=True))
    (tmp_path / "ll.csv").write_text("lon,lat\n" + rows)
    assert np.allclose(read_landmarks(tmp_path / "ll.csv", frame), xy, atol=1e-3)
    masts = read_landmarks(trip / "map.osm", frame)  # the OSM map's masts (with map errors)
    r = compare_to_trip(masts, trip)
    assert r["matched"] > 0.8 * r["truth"] and r["radius_m"] == 1.5


def test_bad_landmark_inputs_are_one_line(trip: Path, tmp_path: Path) -> None:
    frame = read_frame(trip / "frame.json")
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="x,y or lon,lat"):
        read_landmarks(tmp_path / "bad.csv", frame)
    (tmp_path / "nan.csv").write_text("x,y\n1,oops\n")
    with pytest.raises(InputError, match="not numbers"):
        read_landmarks(tmp_path / "nan.csv", frame)
    with pytest.raises(InputError, match="not found"):
        read_landmarks(tmp_path / "none.csv", frame)
    with pytest.raises(InputError, match="no scans"):
        build_landmarks(tmp_path, None)
    with pytest.raises(InputError, match="'truth' or 'gnss'"):
        build_landmarks(trip, None, source="lidar")
