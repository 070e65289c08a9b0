"""Intensity conventions, the ``--randomise`` draws of the new sensor settings, the options."""

import numpy as np
import pytest
from test_sensor_presets import box_scene, cfg_of

from synthetic.cli import main
from synthetic.lidar import LidarConfig
from synthetic.sensor_intensity import CONVENTIONS, INTENSITY_RANGES
from synthetic.sensors import MOUNT_HEIGHTS_M, PRESETS, RANDOM_RANGES, SENSORS, draw_sensor


def _wall_at(x, convention):
    cfg = cfg_of(
        "os1-64",
        columns=1024,
        hfov_deg=20.0,
        ego="none",
        intensity_convention=convention,
        elevations_deg=(1.0, 0.0, -1.0),
        channels=3,
        dropout=0.0,
    )
    pts, _ = box_scene(cfg, half=x, floor=-50.0, ceiling=50.0, refl=0.5).scan(
        np.eye(4), np.random.default_rng(0)
    )
    return pts[:, 3]


def test_the_conventions_give_their_ranges():
    cfg = cfg_of("os1-64", columns=256, dropout=0.0)
    got = {}
    for conv in CONVENTIONS:
        c = cfg.model_copy(update={"intensity_convention": conv})
        pts, _ = box_scene(c, floor=-c.height_m).scan(np.eye(4), np.random.default_rng(0))
        lo, hi = INTENSITY_RANGES[conv]
        assert pts[:, 3].min() >= lo and pts[:, 3].max() <= hi, conv
        if conv != "float":
            assert np.array_equal(pts[:, 3], np.round(pts[:, 3])), conv  # whole counts
        got[conv] = pts[:, 3].astype(np.float64)
    assert got["float"].max() <= 1.0 and np.ptp(got["float"]) > 0.1
    np.testing.assert_allclose(got["uint8"], np.round(got["float"] * 255), atol=1.0)
    np.testing.assert_allclose(got["uint16"], np.round(got["float"] * 65535), atol=2.0)
    assert np.ptp(got["raw"]) > 1000 and np.ptp(got["reflectivity"]) > 10


def test_reflectivity_is_range_independent_and_raw_falls_with_range():
    near, far = _wall_at(10.0, "reflectivity"), _wall_at(40.0, "reflectivity")
    assert np.median(near) == pytest.approx(np.median(far), rel=0.06)
    assert 40 <= np.median(near) <= 52  # a 50 % wall at normal incidence
    raw_near, raw_far = _wall_at(10.0, "raw"), _wall_at(40.0, "raw")
    assert np.median(raw_near) / np.median(raw_far) == pytest.approx(16.0, rel=0.15)


def test_randomise_draws_the_mount_and_the_convention_in_their_ranges():
    seen, conv, pitches = set(), set(), []
    for k in range(80):
        f, _ = draw_sensor(np.random.default_rng(k))
        p = PRESETS[f["sensor"]]
        seen.add(f["sensor"])
        conv.add(f["intensity_convention"])
        pitches.append(f["pitch_deg"])
        lo, hi = MOUNT_HEIGHTS_M[p.mount]
        assert lo <= f["height_m"] <= hi and RANDOM_RANGES["pitch_deg"][0] <= f["pitch_deg"] <= 5
        if p.firing_hz:
            assert f["columns"] * f["rate_hz"] == pytest.approx(p.firing_hz)
        if p.window_deg < 360:
            assert f["hfov_deg"] == p.window_deg and not f["columns_per_rev"]
        LidarConfig(**f)
    assert seen == set(SENSORS) - {"generic"} and conv == set(CONVENTIONS)
    assert min(pitches) < -7 and max(pitches) > 2


def test_bad_mount_options_are_one_line(capsys):
    for argv, match in (
        (["--sensor-pitch-deg", "30"], "--sensor-pitch-deg must be between -20 and 20"),
        (["--sensor-height-m", "0.5"], "--sensor-height-m must be between 1.5 and 5 m"),
        (["--intensity-convention", "lux"], "lux"),
    ):
        assert main(["trip", "/nonexistent/never", *argv, "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert match in err, err
