"""Trips whose map and GNSS are as patchy as OpenStreetMap and real receivers: the options."""

from __future__ import annotations

import json

import numpy as np
import pytest

from synthetic.osm import MapErrors
from synthetic.trip import generate_trip


@pytest.fixture(scope="module")
def trips(tmp_path_factory):
    root = tmp_path_factory.mktemp("patchy")
    usual = generate_trip(root / "usual", seed=5, duration=3.0, progress=False)
    errors = MapErrors.of_options(0.3, 0.2, 5.0, 2.0)
    patchy = generate_trip(root / "patchy", seed=5, duration=3.0, progress=False,
                           map_errors=errors, gnss_outage_s=1.5, gnss_sigma_m=1.5,
                           gnss_bias_m=2.0)  # fmt: skip
    return usual, patchy


def test_the_map_keeps_the_share_of_masts_asked_and_moves_them_as_far(trips):
    usual, patchy = trips
    meta = json.loads((patchy / "trip.json").read_text())
    assert meta["map_settings"]["p_missing"] == pytest.approx(0.7)
    err = meta["map_errors"]
    n = len(err["mast_node_ids"])
    kept = sum(i is not None for i in err["mast_node_ids"])
    assert abs(kept / n - 0.3) < 0.2 and kept == (patchy / "map.osm").read_text().count(
        "catenary_mast"
    )
    shift = np.linalg.norm(np.asarray(err["mast_shift_m"]).reshape(-1, 2), axis=1)
    assert len(shift) and shift.min() >= 0.3 - 1e-9 and shift.max() <= 5.0 + 1e-9
    assert "map_settings" not in json.loads((usual / "trip.json").read_text())


def test_the_outage_takes_out_the_fixes_mid_trip_and_nothing_else(trips):
    usual, patchy = trips
    t_usual = np.genfromtxt(usual / "gnss.csv", delimiter=",", names=True)["t"]
    t_patchy = np.genfromtxt(patchy / "gnss.csv", delimiter=",", names=True)["t"]
    gone = np.setdiff1d(t_usual, t_patchy)
    assert len(gone) and gone.min() >= 0.75 - 1e-9 and gone.max() < 2.25
    assert set(t_patchy) <= set(t_usual)  # the other fixes stay as they were
    assert (patchy / "velodyne").is_dir()


def test_bad_map_options_are_one_line():
    from synthetic.limits import SettingError

    with pytest.raises(SettingError, match="more than the masts kept"):
        MapErrors.of_options(0.2, 0.9, None, None)
    assert MapErrors.of_options(None, None, None, None) is None


def test_the_receiver_noise_asked(trips):
    usual, patchy = trips
    gnss = json.loads((patchy / "trip.json").read_text())["gnss"]
    assert gnss["sigma_m"] == 1.5 and gnss["bias_sigma_m"] == 2.0
    assert json.loads((usual / "trip.json").read_text())["gnss"]["sigma_m"] < 0.41
