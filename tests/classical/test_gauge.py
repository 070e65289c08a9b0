"""Gauge is a setting: measured on every track, and a warning when it disagrees."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from _wire_data import iou, wire_tile

from railseg.classical import classify
from railseg.classical.config import ClassicalConfig
from railseg.classical.rails import detect_tracks
from railseg.classical.rails_config import RailsConfig


def _cfg(gauge: float) -> ClassicalConfig:
    return ClassicalConfig(rails=RailsConfig(gauge=gauge))


@pytest.mark.parametrize("gauge", [1.524, 1.0])
def test_other_gauge_found_and_measured_when_set(gauge):
    w = wire_tile(5, 2, gauge=gauge)
    tracks = detect_tracks(w.xyz, RailsConfig(gauge=gauge))
    assert len(tracks) == 2
    assert all(abs(t.gauge - gauge) < 0.02 for t in tracks)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # agreeing gauge: silence
        idx, _ = classify(w.xyz, np.ones(len(w.xyz), np.uint8), _cfg(gauge))
    assert iou(idx == 1, w.codes, 10) > 0.8


def test_gauge_off_the_setting_warns():
    w = wire_tile(5, 2, gauge=1.524)
    with pytest.warns(
        UserWarning,
        match=r"measured track gauge 1\.5\d\d m differs from the "
        r"setting rails\.gauge=1\.435 m on most of the track; set rails\.gauge",
    ):
        classify(w.xyz, np.ones(len(w.xyz), np.uint8), _cfg(1.435))  # fmt: skip


def test_standard_gauge_is_silent(small_tile):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        classify(small_tile["xyz"], small_tile["input_codes"], ClassicalConfig())
