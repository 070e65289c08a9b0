"""Coarse stage: local ground level with or without pre-classified ground, data-driven bands."""

from __future__ import annotations

import numpy as np

from railseg.classical.coarse import (
    BED,
    CONTACT,
    coarse_classes,
    estimate_bands,
    ground_level,
    heights_above_rails,
)
from railseg.classical.config import CoarseConfig
from railseg.classical.tracks import tracks_from_truth


def test_ground_level_same_with_or_without_ground_class(small_tile):
    xyz = small_tile["xyz"].astype(np.float64)
    cfg = CoarseConfig()
    plain = ground_level(xyz, np.ones(len(xyz), np.uint8), cfg)
    pre = ground_level(xyz, small_tile["input_codes"], cfg)
    ground = small_tile["codes"] == 2
    for g in (plain, pre):
        err = np.abs(g(xyz[ground, :2]) - xyz[ground, 2])
        assert np.median(err) < 0.15


def test_bands_follow_the_data(small_tile):
    xyz = small_tile["xyz"].astype(np.float64)
    tracks = tracks_from_truth(small_tile["meta"], small_tile["origin"])
    bands = estimate_bands(xyz, tracks, CoarseConfig())
    assert bands is not None
    h, _ = heights_above_rails(xyz, tracks)
    contact_h = np.median(h[small_tile["codes"] == 14])
    assert bands.contact[0] <= contact_h <= bands.contact[1]
    assert bands.catenary[0] >= bands.contact[1] - 1e-9
    cls = coarse_classes(xyz, tracks, bands, CoarseConfig())
    assert np.mean(cls[small_tile["codes"] == 10] == BED) > 0.95
    assert np.mean(cls[small_tile["codes"] == 14] == CONTACT) > 0.8


def test_no_tracks_no_bands():
    xyz = np.random.default_rng(0).uniform(0, 10, (100, 3))
    assert estimate_bands(xyz, [], CoarseConfig()) is None
