"""Shared neighbourhood geometry against plain numpy."""

from __future__ import annotations

import numpy as np

from railseg.features import (
    cell_ids,
    eigen_features,
    ground_grid,
    group_covariance,
    group_quantiles,
    knn_neighbourhoods,
    padded_covariance,
)


def test_group_quantiles_match_numpy():
    rng = np.random.default_rng(0)
    ids = rng.integers(0, 20, 5000)
    v = rng.normal(0, 3, 5000)
    q = group_quantiles(ids, v, [0.0, 0.5, 1.0])
    for g in range(20):
        s = np.sort(v[ids == g])
        np.testing.assert_allclose(q[g], [s[0], s[(len(s) - 1) // 2], s[-1]], atol=1e-3)


def test_group_covariance_and_features():
    rng = np.random.default_rng(1)
    line = np.column_stack([rng.uniform(0, 5, 300), rng.normal(0, 0.01, 300), np.zeros(300)])
    plane = np.column_stack([rng.uniform(0, 5, 300), rng.uniform(0, 5, 300), np.zeros(300)])
    pole = np.column_stack([np.zeros(300), np.zeros(300), rng.uniform(0, 5, 300)])
    xyz = np.concatenate([line, plane, pole]) + 1000.0
    ids = np.repeat([0, 1, 2], 300)
    cnt, mean, cov = group_covariance(ids, xyz)
    np.testing.assert_allclose(cov[1], np.cov(plane.T, bias=True), atol=1e-6)
    np.testing.assert_allclose(mean[2], pole.mean(axis=0) + 1000.0, atol=1e-6)
    f = eigen_features(cov)
    assert f["linearity"][0] > 0.9 and f["planarity"][1] > 0.8 and f["verticality"][2] > 0.99
    assert np.all(np.diff(f["lambda"], axis=1) <= 0)


def test_padded_neighbourhood_covariance():
    p = np.random.default_rng(2).uniform(0, 1, (400, 3))
    idx, valid = knn_neighbourhoods(p, p[:5], radius=10.0, k=400)
    assert valid.all()
    np.testing.assert_allclose(padded_covariance(p, idx, valid)[0], np.cov(p.T, bias=True))


def test_ground_grid_ignores_a_roof():
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 40, (20000, 2))
    z = 0.05 * xy[:, 0] + rng.normal(0, 0.02, len(xy))
    roof = (np.abs(xy - 20) < 5).all(axis=1)
    z[roof] += 8.0
    g = ground_grid(np.column_stack([xy, z]), cell=1.0)
    assert np.abs(g(xy) - 0.05 * xy[:, 0]).max() < 1.0
    ids, (lo, shape) = cell_ids(xy, 1.0)
    assert ids.max() < shape[0] * shape[1]
