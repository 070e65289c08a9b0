"""Robust pipeline: labels, pseudo-label probabilities, no-railway behaviour, determinism."""

from __future__ import annotations

import numpy as np
from tiledata import flat_ground

from railseg import classes
from railseg.classical import classify
from railseg.classical.config import ClassicalConfig
from railseg.classical.labels import to_probs


def test_robust_labels_rails_and_probs(small_tile):
    idx, probs = classify(small_tile["xyz"], small_tile["input_codes"], ClassicalConfig())
    truth = classes.codes_to_indices(small_tile["codes"], truth=True)
    valid = truth != classes.IGNORE_INDEX
    r, t = idx[valid] == classes.RAIL, truth[valid] == classes.RAIL
    assert (r & t).sum() / (r | t).sum() > 0.8
    assert probs.shape == (len(idx), classes.NUM_CLASSES) and probs.dtype == np.float32
    np.testing.assert_allclose(probs.sum(axis=1), 1.0, atol=1e-5)
    assert np.array_equal(probs.argmax(axis=1)[idx == classes.RAIL], idx[idx == classes.RAIL])


def test_deterministic(small_tile):
    a = classify(small_tile["xyz"], small_tile["input_codes"], ClassicalConfig())
    b = classify(small_tile["xyz"], small_tile["input_codes"], ClassicalConfig())
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_no_railway_is_all_other():
    xyz = (flat_ground() - [85000.0, 446000.0, 0.0]).astype(np.float32)
    idx, probs = classify(xyz, np.ones(len(xyz), np.uint8), ClassicalConfig())
    assert np.all(idx == classes.OTHER) and np.all(probs[:, classes.OTHER] == 1.0)


def test_to_probs_puts_the_rest_on_other():
    p = to_probs(np.array([0, 1, 4], np.uint8), np.array([1.0, 0.7, 0.9], np.float32))
    np.testing.assert_allclose(p[1], [0.3, 0.7, 0, 0, 0], atol=1e-6)
    np.testing.assert_allclose(p[2, [0, 4]], [0.1, 0.9], atol=1e-6)
