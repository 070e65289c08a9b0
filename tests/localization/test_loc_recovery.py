"""Reseeding along the track (railseg.localization.recovery): a filter that the odometry left
metres behind, with no GNSS after its start, comes back by the poles it sees."""

from __future__ import annotations

import numpy as np
from loc_trips import two_track_edges

from railseg.localization.mcl import FilterConfig, RailMcl
from railseg.localization.measure import MeasureConfig
from railseg.localization.railmap import RailMap


def _map() -> tuple[RailMap, np.ndarray]:
    rng = np.random.default_rng(3)
    xs = np.cumsum(rng.uniform(40, 60, 30)) - 100
    poles = np.column_stack([xs, np.full(30, -3.2)])
    return RailMap(two_track_edges(-200, 1500), poles, np.zeros((0, 2))), poles


def _run(cfg: FilterConfig, seed: int = 0) -> np.ndarray:
    """120 scans at 2 m each; scans 20-34 the odometry reports 1.6 m short of 2 m (a train
    passing: 5.6 m lost in all); poles within 50 m ahead on every scan; one fix, at the start."""
    rmap, poles = _map()
    rng = np.random.default_rng(100)
    f = RailMcl(rmap, cfg, MeasureConfig(), seed=seed)
    f.start(np.array([0.0, 0.0]), 0.5)
    err = []
    for k in range(120):
        x = 2.0 * (k + 1)
        rel = poles - [x, 0.0]
        feet = rel[(rel[:, 0] > 3) & (rel[:, 0] < 50)]
        feet = feet + rng.normal(0, 0.1, feet.shape)
        dx = (1.6 if 20 <= k < 34 else 2.0) + rng.normal(0, 0.03)
        est = f.step(dx, 0.0, 0.0, False, feet, np.full(len(feet), 0.3))
        err.append(est.xy[0] - x)
    return np.array(err)


def test_reseeding_brings_a_filter_left_behind_back() -> None:
    off = _run(FilterConfig(particles=400, reseed_fraction=0.0))
    on = _run(FilterConfig(particles=400))
    assert np.all(np.abs(off[-20:]) > 3.0)  # the poles alone cannot pull it back
    assert np.all(np.abs(on[-20:]) < 0.5)
    assert np.abs(on[:18]).max() < 0.5  # and it costs nothing while the filter is right


def test_reseeding_is_seeded_and_needs_poles() -> None:
    cfg = FilterConfig(particles=400)
    a, b = _run(cfg, seed=4), _run(cfg, seed=4)
    assert a.tobytes() == b.tobytes()
    rmap, _ = _map()
    f = RailMcl(rmap, cfg, MeasureConfig(), seed=0)
    f.start(np.array([0.0, 0.0]), 0.5)
    f.step(2.0, 0.0, 0.0, False, np.zeros((0, 2)), np.zeros(0))
    state = (f.edge.copy(), f.frac.copy())
    assert f.reseed_along(0) == 0  # no poles seen: nothing to judge them by
    assert np.array_equal(f.edge, state[0]) and np.array_equal(f.frac, state[1])
    moved = f.reseed_along(3)
    assert 0 < moved < 400 and np.count_nonzero(f.frac != state[1]) <= moved
    f.spread = f.cfg.reseed_max_spread_m + 1.0  # the particles cover metres already
    assert f.reseed_along(3) == 0
