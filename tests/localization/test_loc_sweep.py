"""The sensor sweep of a trip: declared in trip.json, resolved for deskewing, used by both the
replay's odometry and the landmark map."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from railseg.errors import InputError
from railseg.localization.config import LocalizationConfig
from railseg.localization.landmark_map import LandmarkMapConfig, compare_landmarks
from railseg.localization.landmark_trip import build_landmarks
from railseg.localization.sweep import (
    DEFAULT_SWEEP,
    column_fraction,
    declared_sweep,
    resolve_sweep,
)
from synthetic.lidar import column_azimuths
from synthetic.sensor_config import lidar_config
from synthetic.sensors import SENSORS


def _declare(root: Path, lidar: object) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    (root / "trip.json").write_text(json.dumps({"seed": 0, "lidar": lidar}))
    return root


@pytest.mark.parametrize("sensor", SENSORS)
def test_the_declared_sweep_times_the_generators_columns(sensor: str, tmp_path: Path) -> None:
    """For every synthetic sensor, the sweep read from its trip.json gives each column the time
    the generator cast it at (within one column)."""
    cfg, _ = lidar_config(np.random.default_rng(0), sensor)
    start, sweep = declared_sweep(_declare(tmp_path, cfg.model_dump()))
    az, frac = column_azimuths(cfg)
    got = column_fraction(np.column_stack([np.cos(az), np.sin(az)]), start, sweep)
    n = cfg.columns if cfg.columns_per_rev else cfg.columns - 1
    assert np.abs(got - frac).max() <= 1.0 / n + 1e-9
    expect = DEFAULT_SWEEP if cfg.columns_per_rev else (cfg.hfov_deg / 2, cfg.hfov_deg)
    assert (start, sweep) == pytest.approx(expect)


def test_settings_win_then_the_trip_then_the_default(tmp_path: Path) -> None:
    generic = _declare(tmp_path / "g", {"hfov_deg": 120.0, "columns_per_rev": False})
    assert resolve_sweep(None, None, generic) == (60.0, 120.0)
    assert resolve_sweep(90.0, None, generic) == (90.0, 120.0)
    assert resolve_sweep(10.0, 20.0, generic) == (10.0, 20.0)
    assert resolve_sweep(None, None, tmp_path / "none") == DEFAULT_SWEEP  # no trip.json
    assert resolve_sweep(None, None, None) == DEFAULT_SWEEP
    own = _declare(tmp_path / "o", {"sweep_start_deg": 45.0, "sweep_deg": 90.0})
    assert declared_sweep(own) == (45.0, 90.0)
    assert declared_sweep(_declare(tmp_path / "n", None)) is None


@pytest.mark.parametrize(
    ("lidar", "match"),
    [({"sweep_start_deg": 0.0, "sweep_deg": "x"}, "lidar.sweep_deg is not a number"),
     ({"sweep_start_deg": 0.0}, "lidar.sweep_deg is missing"),
     ({"hfov_deg": 400.0}, r"\(0, 360\]"), ({"hfov_deg": float("nan")}, "not finite")],
)  # fmt: skip
def test_a_bad_declaration_is_one_line(tmp_path: Path, lidar: dict, match: str) -> None:
    with pytest.raises(InputError, match=match) as exc:
        declared_sweep(_declare(tmp_path, lidar))
    assert "\n" not in str(exc.value)
    (tmp_path / "trip.json").write_text("{not json")
    with pytest.raises(InputError, match="cannot read the trip's metadata"):
        declared_sweep(tmp_path)


def _moving_trip(root: Path, lidar: dict, v: float = 30.0, scans: int = 10) -> np.ndarray:
    """A trip folder along local x at ``v`` m/s (one-point scans) and its masts (M, 2)."""
    (root / "velodyne").mkdir(parents=True)
    _declare(root, lidar)
    (root / "frame.json").write_text(json.dumps({"crs": "EPSG:25832", "origin": [6e5, 5.8e6, 0]}))
    t = 0.1 * np.arange(1, scans + 1)
    (root / "times.txt").write_text("".join(f"{x:.3f}\n" for x in t))
    (root / "poses.txt").write_text("".join(f"1 0 0 {v * x:.4f} 0 1 0 0 0 0 1 0\n" for x in t))
    for k in range(scans):
        np.zeros((1, 4), np.float32).tofile(root / "velodyne" / f"{k:06d}.bin")
    xs = np.arange(-20.0, 60.0, 12.5)  # each seen in 3 scans or more
    return np.column_stack([xs, np.where(np.arange(len(xs)) % 2 == 0, 3.5, -3.5)])


def _seen_as_measured(masts: np.ndarray, sweep: tuple[float, float], v: float):
    """A detector that returns each mast where the moving sensor saw it: at its column's time
    (``sweep``), not at the sweep end."""
    calls = iter(range(1000))

    def detector(scan: np.ndarray) -> np.ndarray:
        end = v * 0.1 * (next(calls) + 1)
        local = masts - [end, 0.0]
        for _ in range(5):  # the column time depends on where the mast appears
            seen_from = end - (1.0 - column_fraction(local, *sweep)) * v * 0.1
            local = masts - np.column_stack([seen_from, np.zeros(len(masts))])
        return local[np.hypot(*local.T) < 40.0]

    return detector


def test_the_landmark_map_deskews_with_the_trips_sensor(tmp_path: Path) -> None:
    os1 = {"sensor": "os1-128", "hfov_deg": 360.0, "columns_per_rev": True}
    trip = tmp_path / "os1"
    masts = _moving_trip(trip, os1)
    detector = _seen_as_measured(masts, DEFAULT_SWEEP, 30.0)
    marks = build_landmarks(trip, None, "truth", detector)  # sweep settings left at null
    good = compare_landmarks(marks.xy, masts, 0.5)
    assert good["matched"] == len(masts) and good["max_m"] < 0.02
    old = LocalizationConfig(landmark_map=LandmarkMapConfig(sweep_start_deg=60, sweep_deg=120))
    detector = _seen_as_measured(masts, DEFAULT_SWEEP, 30.0)
    wrong = compare_landmarks(build_landmarks(trip, None, "truth", detector, old).xy, masts, 5.0)
    assert wrong["max_m"] > 1.0  # the old generic 120-degree default misplaces masts behind


def test_the_replay_deskews_with_the_trips_sensor(tmp_path: Path) -> None:
    from loc_trips import make_trip

    from railseg.localization.replay import replay

    trip = make_trip(tmp_path / "trip", scans=4)
    cfg = LocalizationConfig()
    cfg.filter.particles = 50
    res = replay(trip, tmp_path / "a", cfg=cfg, progress=False)
    assert res.metrics["sweep_deg"] == list(DEFAULT_SWEEP)  # a trip that declares nothing,
    assert res.metrics["sweep"]["deskew"] is False  # and whose scans show no sweep: no deskew
    assert "not deskewed" in res.metrics["sweep"]["source"]
    _declare(trip, {"sensor": "generic", "hfov_deg": 120.0, "columns_per_rev": False})
    res = replay(trip, tmp_path / "b", cfg=cfg, progress=False)
    assert res.metrics["sweep_deg"] == [60.0, 120.0]
    assert res.metrics["sweep"] == {"deskew": True, "source": "trip.json"}
    cfg.odometry.sweep_start_deg = 90.0
    assert replay(trip, tmp_path / "c", cfg=cfg, progress=False).metrics["sweep_deg"] == [90, 120]
