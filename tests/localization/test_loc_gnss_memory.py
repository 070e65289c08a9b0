"""The per-particle GNSS bias (measure.GnssMemory): correlated fixes count once per tau."""

from __future__ import annotations

import numpy as np

from railseg.localization.measure import GnssMemory, MeasureConfig, gnss_loglik


def _penalty(cfg: MeasureConfig, bias: np.ndarray) -> float:
    """Log-likelihood of the true particle minus that of one 3 m along, over 1 Hz fixes."""
    xy = np.array([[0.0, 0.0], [3.0, 0.0]])
    mem, total = GnssMemory(cfg, 2), np.zeros(2)
    for t, b in enumerate(bias):
        total += mem.loglik(xy, np.array([b, 0.0]), 0.3, float(t))
    return float(total[0] - total[1])


def test_a_lasting_bias_weighs_less_than_independent_fixes() -> None:
    steady = np.full(20, 1.0)  # 20 s of multipath 1 m ahead
    slow, fast = MeasureConfig(gnss_tau_s=10.0), MeasureConfig(gnss_tau_s=1e-6)
    independent = sum(
        float(
            np.subtract(*gnss_loglik(np.array([[0.0, 0], [3.0, 0]]), np.array([1.0, 0]), 0.3, fast))
        )  # fmt: skip
        for _ in steady
    )
    assert np.isclose(_penalty(fast, steady), independent)  # tau -> 0: the independent fixes
    assert 0 < _penalty(slow, steady) < 0.3 * independent


def test_memory_follows_resampling_and_forgets_moved_particles() -> None:
    cfg = MeasureConfig(gnss_tau_s=10.0)
    mem = GnssMemory(cfg, 3)
    mem.loglik(np.zeros((3, 2)) + [[0, 0], [1, 0], [2, 0]], np.array([2.0, 0.0]), 0.3, 0.0)
    before = mem.m.copy()
    mem.select(np.array([2, 2, 0]))
    assert np.array_equal(mem.m, before[[2, 2, 0]])
    mem.forget(np.array([1]))
    assert np.array_equal(mem.m[1], [0.0, 0.0]) and mem.p[1] == cfg.gnss_bias_m**2
    assert mem.p[0] < cfg.gnss_bias_m**2  # the others learnt from the fix
