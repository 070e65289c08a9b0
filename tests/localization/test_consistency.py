"""The filter's consistency and the odometry's drift, on errors of a known distribution."""

from __future__ import annotations

import numpy as np

from railseg.localization.consistency import WITHIN_2_SIGMA, consistency, odometry_drift


def _track(n: int = 4000) -> tuple[np.ndarray, np.ndarray]:
    x = np.arange(n, dtype=np.float64) * 2.5
    return np.column_stack([x, np.zeros(n)]), np.zeros(n)


def test_errors_of_the_spread_are_consistent_and_others_are_not():
    gt, yaw = _track()
    rng = np.random.default_rng(0)
    sigma = rng.uniform(0.2, 3.0, len(gt))
    est = gt + np.column_stack([rng.normal(0.0, sigma), rng.normal(0, 5, len(gt))])  # cross too
    ok = consistency(est, gt, yaw, sigma)
    assert abs(ok["nees_mean"] - 1.0) < 0.1
    assert abs(ok["within_2_sigma"] - WITHIN_2_SIGMA) < 0.02
    over = consistency(est, gt, yaw, sigma / 5)  # the filter claims 5 times too little
    assert over["nees_mean"] > 20 and over["within_2_sigma"] < 0.5


def test_drift_is_the_odometrys_share_of_the_distance():
    gt, _ = _track(101)
    dx = np.full(101, 2.5 * 0.98)  # 2 % too little motion
    dx[0] = np.nan
    dx[50:60] = np.nan  # degenerate: not counted
    got = odometry_drift(dx, gt)
    assert abs(got["drift_pct"] + 2.0) < 1e-9
    assert abs(got["distance_m"] - 2.5 * 90) < 1e-9 and abs(got["scans_held"] - 0.9) < 1e-9
