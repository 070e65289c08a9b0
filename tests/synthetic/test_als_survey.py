"""ALS survey presets: corridor flights along the track, densities 8-150 pts/m², --randomise."""

from __future__ import annotations

import numpy as np
import pytest

from synthetic.limits import SettingError
from synthetic.survey import RANGES, SURVEYS, ALSParams
from synthetic.tiles import generate_tiles, make_tile

SWEPT = ("altitude", "density", "speed", "max_scan_angle", "divergence", "overlap", "wire_gain",
         "range_noise", "range_gate", "strip_dz", "strip_dxy", "boresight_deg",
         "intensity_gain")  # fmt: skip


def _inside(p: ALSParams, full: bool) -> None:
    for name in SWEPT:
        per = RANGES[name]
        lo, hi = per.get(p.survey, per.get("*"))[1 if full else 0]
        assert lo - 1e-12 <= getattr(p, name) <= hi + 1e-12, (p.survey, name)


def test_default_is_a_helicopter_corridor_flight_along_the_track():
    p = ALSParams.draw(np.random.default_rng(0), track_heading=1.0, track_point=(50.0, 60.0))
    assert p.survey == "helicopter" and 50 <= p.altitude <= 400
    assert abs(p.flight_heading - 1.0) <= np.radians(3) + 1e-12
    assert p.line_point == (50.0, 60.0) and 1 <= len(p.strip_offsets) <= 3
    _inside(p, full=False)


def test_randomise_draws_every_parameter_across_its_full_range():
    rng = np.random.default_rng(1)
    draws = [ALSParams.draw(rng, randomise=True, track_heading=0.0, track_point=(0.0, 0.0))
             for _ in range(60)]  # fmt: skip
    assert {p.survey for p in draws} == set(SURVEYS)
    for p in draws:
        _inside(p, full=True)
        assert (p.line_point is None) == (p.survey == "fixed-wing")
    typical = [ALSParams.draw(np.random.default_rng(s), survey="uav") for s in range(10)]
    for p in typical:
        _inside(p, full=False)
    again = ALSParams.draw(np.random.default_rng(1), randomise=True, track_heading=0.0,
                           track_point=(0.0, 0.0))  # fmt: skip
    assert again == draws[0]  # same generator, same survey


@pytest.mark.parametrize(("survey", "density"), [("fixed-wing", 8.0), ("uav", 150.0)])
def test_density_over_the_covered_area(survey, density):
    pts, _, meta = make_tile(4, 0, size=30.0, density=density, survey=survey, n_tracks=1)
    assert meta["als"]["survey"] == survey
    first = pts["return_number"] == 1
    xy = pts["xyz"][first, :2] - np.asarray(meta["origin"][:2])
    cells = np.unique(np.floor(xy / 2.0).astype(int), axis=0)  # covered 2 m cells
    measured = first.sum() / (4.0 * len(cells))
    assert 0.7 * density < measured < 1.3 * density


def test_helicopter_tile_covers_the_track():
    pts, scene, meta = make_tile(6, 0, size=100.0, density=20.0, survey="helicopter")
    assert meta["als"]["strip_offsets"] and (pts["classification"] == 10).sum() > 100
    h = meta["corridor"]["heading_rad"]
    dev = np.angle(np.exp(1j * (meta["als"]["flight_heading"] - h)))
    assert abs(dev) <= np.radians(1) + 1e-9  # typical: within 1 degree of the track


def test_too_many_points_are_refused_before_the_folder_is_touched(tmp_path):
    with pytest.raises(SettingError, match="use --size 316 or less"):
        generate_tiles(tmp_path / "big", size=500.0, density=150.0, progress=False)
    with pytest.raises(SettingError, match="survey"):
        generate_tiles(tmp_path / "big", size=50.0, survey="balloon", progress=False)
    assert not (tmp_path / "big").exists()


def test_randomised_tile_is_reproducible():
    a, _, ma = make_tile(8, 1, size=30.0, density=8.0, randomise=True)
    b, _, mb = make_tile(8, 1, size=30.0, density=8.0, randomise=True)
    assert ma["als"]["survey"] in SURVEYS and ma["als"] == mb["als"]
    assert np.array_equal(a["xyz"], b["xyz"]) and np.array_equal(a["intensity"], b["intensity"])
