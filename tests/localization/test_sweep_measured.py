"""A sweep measured from the scans where nothing declares one, and no deskew where the points
cannot tell when each was taken."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railseg.localization.config import LocalizationConfig
from railseg.localization.sweep import DEFAULT_SWEEP, choose_sweep, measure_sweep


def _frame(order: str, fov: float = 360.0, rings: int = 16, cols: int = 512) -> np.ndarray:
    """A frame of ``rings`` x ``cols`` returns on a 20 m cylinder, stored as a unit stores it."""
    az = np.radians(fov / 2 - (np.arange(cols) + 0.5) * fov / cols)  # clockwise from the left
    z = np.linspace(-2.0, 2.0, rings)
    a, h = (np.tile(az, rings), np.repeat(z, cols)) if order == "rings" else (
        np.repeat(az, rings), np.tile(z, cols))  # fmt: skip
    pts = np.column_stack([20 * np.cos(a), 20 * np.sin(a), h, np.ones_like(a)])
    return pts.astype(np.float32)


@pytest.mark.parametrize("order", ["rings", "columns"])
def test_a_full_clockwise_frame_is_measured(order: str) -> None:
    assert measure_sweep(_frame(order)) == DEFAULT_SWEEP


def test_what_cannot_be_measured() -> None:
    rng = np.random.default_rng(0)
    full = _frame("columns")
    assert measure_sweep(full[rng.permutation(len(full))]) is None  # no order: a raster
    assert measure_sweep(full[::-1]) is None  # counter-clockwise
    assert measure_sweep(_frame("columns", fov=120.0)) is None  # a window: timing unknown
    assert measure_sweep(full[:50]) is None  # too few points


def test_the_choice_and_where_it_came_from(tmp_path: Path) -> None:
    window = [_frame("columns", fov=120.0)]
    got = choose_sweep(None, None, tmp_path, window)
    assert not got.deskew and "not deskewed" in got.source
    got = choose_sweep(None, None, tmp_path, iter([np.zeros((0, 4)), _frame("rings")]))
    assert got.deskew and got.source == "measured from the scans"
    assert (got.start_deg, got.sweep_deg) == DEFAULT_SWEEP
    got = choose_sweep(60.0, 120.0, tmp_path, window)
    assert got.deskew and got.source == "settings" and got.sweep_deg == 120.0
    got = choose_sweep(None, None, tmp_path, [_frame("rings")], deskew=False)
    assert not got.deskew and got.source == "deskew off in the settings"
    (tmp_path / "trip.json").write_text('{"lidar": {"hfov_deg": 120.0}}')
    got = choose_sweep(None, None, tmp_path, window)
    assert got.deskew and got.source == "trip.json" and (got.start_deg, got.sweep_deg) == (60, 120)


def test_the_localizer_measures_its_first_scan() -> None:
    from loc_trips import two_track_edges

    from railseg.localization.localizer import Localizer
    from railseg.localization.railmap import RailMap

    rmap = RailMap(two_track_edges(-50.0, 500.0), np.zeros((0, 2)), np.zeros((0, 2)))
    for frame, deskew in ((_frame("rings"), True), (_frame("columns", fov=120.0), False)):
        with Localizer(rmap, LocalizationConfig(), landmarks="classical") as loc:
            assert loc.sweep_source == "to be measured on the first scan"
            loc.step(frame, 0.0, gnss=(0.0, 10.0, 0.0, 0.5))
            assert loc.config.odometry.deskew is deskew
            assert loc.sensing.ocfg.deskew is deskew


def test_scans_that_cover_less_than_the_declared_sweep_are_said(tmp_path: Path) -> None:
    (tmp_path / "trip.json").write_text('{"lidar": {"columns_per_rev": true}}')  # a 360° unit
    got = choose_sweep(None, None, tmp_path, [_frame("columns", fov=120.0)])
    assert got.deskew and got.sweep_deg == 360.0
    assert got.source == "trip.json (the scans cover 120° of it)"
    assert choose_sweep(None, None, tmp_path, [_frame("rings")]).source == "trip.json"
