"""Memory follows the number of points, not the area they spread over."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from _wire_data import iou

from railseg.classical import classify
from railseg.classical.config import ClassicalConfig

LIMIT_MB = 500.0


def _peak_mb(xyz: np.ndarray, variant: str) -> tuple[float, np.ndarray]:
    """Peak traced memory (MB) of one classification, imports done before, and its labels."""
    classify(xyz[:50], np.ones(50, np.uint8), ClassicalConfig(variant=variant))  # imports
    tracemalloc.start()
    try:
        idx, _ = classify(xyz, np.ones(len(xyz), np.uint8), ClassicalConfig(variant=variant))
        return tracemalloc.get_traced_memory()[1] / 1e6, idx
    finally:
        tracemalloc.stop()


def _far(n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points 50-100 km from the origin."""
    return np.column_stack([rng.uniform(5e4, 1e5, (n, 2)), rng.uniform(0, 30, n)])


@pytest.mark.parametrize("variant", ["robust", "seed"])
def test_thousand_points_over_100_km(small_tile, variant):
    rng = np.random.default_rng(0)
    scatter = np.column_stack([rng.uniform(0, 1e5, (1000, 2)), rng.uniform(0, 30, 1000)])
    part = small_tile["xyz"][rng.choice(len(small_tile["xyz"]), 990, replace=False)]
    for xyz in (scatter, np.vstack([part, _far(10, rng)])):
        peak, idx = _peak_mb(xyz.astype(np.float32), variant)
        assert peak < LIMIT_MB and len(idx) == len(xyz)


def test_far_outliers_keep_the_track(small_tile):
    rng = np.random.default_rng(1)
    xyz = np.vstack([small_tile["xyz"], _far(5, rng)]).astype(np.float32)
    peak, idx = _peak_mb(xyz, "robust")
    assert peak < LIMIT_MB
    n = len(small_tile["xyz"])
    assert iou(idx[:n] == 1, small_tile["codes"], 10) > 0.8
