"""Recovery from the adjacent parallel track: every particle starts on the wrong track."""

from __future__ import annotations

import numpy as np
import pytest
from loc_trips import two_track_edges

from railseg.localization.hop import parallel_hops
from railseg.localization.mcl import FilterConfig, RailMcl
from railseg.localization.measure import MeasureConfig
from railseg.localization.railmap import RailMap

GAP = 4.5  # m between the two tracks


def _map() -> tuple[RailMap, np.ndarray]:
    """Tracks 0 (y = 0) and 1 (y = 4.5) along x, masts beside them at irregular spacing."""
    rng = np.random.default_rng(3)
    edges = two_track_edges(-200, 1200)
    xs = np.cumsum(rng.uniform(30, 60, 40)) - 150
    poles = np.column_stack([xs, np.where(np.arange(40) % 3 == 0, GAP + 3.2, -3.2)])
    return RailMap(edges, poles, np.zeros((0, 2))), poles


def _replay(hop_fraction: float, steps: int = 100, v: float = 2.5) -> tuple[np.ndarray, list]:
    """The train on track 0; the first fix on track 1 and an initial spread (2 m) that holds
    track 1 only. Returns the travel (m) and the estimates per step."""
    rmap, poles = _map()
    rng = np.random.default_rng(100)
    cfg = FilterConfig(particles=400, init_radius_m=2.0, hop_fraction=hop_fraction)
    f = RailMcl(rmap, cfg, MeasureConfig(), seed=0)
    f.start(np.array([0.0, GAP]), 0.5)
    assert np.all(f.edge == 1)  # a real recovery: no particle on the right track
    xs, ests = v * (np.arange(steps) + 1), []
    for k, x in enumerate(xs):
        rel = poles - [x, 0.0]
        vis = rel[(rel[:, 0] > 3) & (rel[:, 0] < 50)]
        feet = vis + rng.normal(0, 0.1, vis.shape)
        fix = (np.array([x, 0.0]) + rng.normal(0, 0.3, 2), 0.5) if k % 10 == 9 else None
        dx = v + rng.normal(0, 0.05)
        ests.append(f.step(dx, 0.0, 0.0, False, feet, np.full(len(feet), 0.3), fix))
    return xs, ests


def _on_track_after(xs: np.ndarray, ests: list) -> float | None:
    """Travel (m) after which every estimate is on track 0; None if never."""
    wrong = np.flatnonzero([e.edge != 0 for e in ests])
    if len(wrong) == 0:
        return 0.0
    return None if wrong[-1] == len(ests) - 1 else float(xs[wrong[-1] + 1])


def test_a_filter_on_the_parallel_track_comes_back_within_200_m() -> None:
    xs, ests = _replay(FilterConfig().hop_fraction)
    back = _on_track_after(xs, ests)
    assert back is not None and back <= 200.0
    est = np.array([e.xy for e in ests])
    late = xs > back + 25.0
    assert np.all(np.abs(est[late, 1]) < 0.6) and np.all(np.abs(est[late, 0] - xs[late]) < 1.0)


def test_without_hops_only_the_gnss_recovery_brings_it_back_later() -> None:
    """Without hops the particles cannot leave track 1 until the along-track error grows past
    the recovery gate (12 m) and particles are drawn anew around the fixes."""
    xs, ests = _replay(0.0)
    hop_xs, hop_ests = _replay(FilterConfig().hop_fraction)
    late, early = _on_track_after(xs, ests), _on_track_after(hop_xs, hop_ests)
    assert late is None or late > early + 25.0
    first = next((i for i, e in enumerate(ests) if e.edge == 0), len(ests))
    assert any(e.recovered for e in ests[: first + 1]) or first == len(ests)


@pytest.mark.parametrize("y", [0.0, GAP])
def test_a_hop_lands_on_the_other_track_beside_the_particle(y: float) -> None:
    rmap, _ = _map()
    n = 400
    xy = np.column_stack([np.linspace(0, 500, n), np.full(n, y)])
    ok, edge, frac, dirn = parallel_hops(rmap, xy, np.zeros(n), np.random.default_rng(1),
                                         2.5, 8.0)  # fmt: skip
    assert 0.2 < ok.mean() < 0.8  # one side has a track, the other none
    foot, _ = rmap.pose(edge[ok], frac[ok])
    assert np.all(edge[ok] == (1 if y == 0.0 else 0)) and np.all(dirn[ok] == 1)
    assert np.allclose(foot[:, 0], xy[ok, 0], atol=1e-6) and np.allclose(foot[:, 1], GAP - y)


def test_replay_started_on_the_parallel_track_is_on_the_right_one_within_200_m(tmp_path) -> None:
    from loc_trips import make_trip

    from railseg.localization.config import LocalizationConfig
    from railseg.localization.replay import replay

    trip = make_trip(tmp_path / "trip", scans=100, gnss_offset=(0.0, GAP))  # 250 m at 25 m/s
    cfg = LocalizationConfig()
    cfg.odometry.deskew = False  # the hand-made scans have no motion distortion
    cfg.filter.particles, cfg.filter.init_radius_m = 200, 2.0  # every particle on track 1
    res = replay(trip, tmp_path / "out", cfg=cfg, seed=1, progress=False)
    y = res.xyz[:, 1]
    assert abs(y[0] - GAP) < 0.5  # it starts on the wrong track
    travel = 25.0 * 0.1 * np.arange(1, len(y) + 1)
    wrong = np.flatnonzero(np.abs(y) > 1.0)
    assert travel[wrong[-1]] < 200.0 and np.all(np.abs(y[travel >= 200.0]) < 0.5)
