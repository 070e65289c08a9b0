"""The rail filter on a two-track map: tracking, correct track, recovery, reproducibility."""

from __future__ import annotations

import numpy as np
import pytest
from loc_trips import two_track_edges

from railseg.localization.mcl import FilterConfig, RailMcl
from railseg.localization.measure import MeasureConfig, landmark_loglik
from railseg.localization.railmap import RailMap


def _map(seed: int = 3) -> tuple[RailMap, np.ndarray]:
    rng = np.random.default_rng(seed)
    edges = two_track_edges(-200, 1200)
    xs = np.cumsum(rng.uniform(30, 60, 40)) - 150
    poles = np.column_stack([xs, np.where(np.arange(40) % 3 == 0, 7.7, -3.2)])
    return RailMap(edges, poles, np.zeros((0, 2))), poles


def _run(rmap: RailMap, poles: np.ndarray, seed: int = 0, steps: int = 80, v: float = 2.5,
         first_fix: tuple[float, float] = (0.0, 0.0), degenerate: bool = False,
         gnss: bool = True) -> tuple[np.ndarray, np.ndarray, list]:  # fmt: skip
    rng = np.random.default_rng(100)
    f = RailMcl(rmap, FilterConfig(particles=400), MeasureConfig(), seed=seed)
    f.start(np.array(first_fix, float), 0.5)
    xs, ests = v * (np.arange(steps) + 1), []
    for k, x in enumerate(xs):
        rel = poles - [x, 0.0]
        vis = rel[(rel[:, 0] > 3) & (rel[:, 0] < 50)]
        feet = vis + rng.normal(0, 0.1, vis.shape)
        fix = (np.array([x, 0.0]) + rng.normal(0, 0.3, 2), 0.5) if gnss and k % 10 == 9 else None
        dx = v * (0.9 if degenerate else 1.0) + rng.normal(0, 0.05)
        ests.append(f.step(dx, 0.0, 0.0, degenerate, feet, np.full(len(feet), 0.3), fix))
    est = np.array([e.xy for e in ests])
    return xs, est, ests


def test_tracks_the_train_on_the_correct_track() -> None:
    rmap, poles = _map()
    xs, est, ests = _run(rmap, poles)
    err = est[20:, 0] - xs[20:]
    assert np.sqrt(np.mean(err**2)) < 0.3
    assert np.all(np.abs(est[20:, 1]) < 0.6)  # track 0, not the one 4.5 m away
    assert all(e.edge == 0 for e in ests[20:])
    assert ests[-1].spread_m < 2.0 and 0 < ests[-1].mass <= 1


def test_same_seed_same_trajectory_bit_for_bit() -> None:
    rmap, poles = _map()
    a = _run(rmap, poles, seed=5, steps=30)[1]
    b = _run(rmap, poles, seed=5, steps=30)[1]
    c = _run(rmap, poles, seed=6, steps=30)[1]
    assert a.tobytes() == b.tobytes() and a.tobytes() != c.tobytes()


@pytest.mark.parametrize("first_fix", [(30.0, 0.0), (0.0, 4.5)])
def test_recovers_from_a_wrong_first_fix(first_fix: tuple[float, float]) -> None:
    rmap, poles = _map()
    xs, est, ests = _run(rmap, poles, steps=80, first_fix=first_fix)  # 200 m of travel
    assert np.all(np.hypot(est[-10:, 0] - xs[-10:], est[-10:, 1]) < 1.0)


def test_degenerate_odometry_is_carried_by_landmarks() -> None:
    rmap, poles = _map()
    xs, est, _ = _run(rmap, poles, degenerate=True, gnss=False)  # speed 10 % short
    assert np.sqrt(np.mean((est[30:, 0] - xs[30:]) ** 2)) < 1.5


def test_landmark_term_is_capped_at_tau() -> None:
    cfg = MeasureConfig()
    poles = np.array([[10.0, 3.0]])
    xy = np.array([[0.0, 0.0], [100.0, 0.0], [300.0, 0.0]])
    ll = landmark_loglik(xy, np.zeros(3), np.array([[10.0, 3.0]]), np.array([0.3]), poles, cfg)
    assert ll[0] == 0.0 and ll[1] == ll[2] < 0


def test_a_pole_seen_while_the_particles_spread_weighs_with_their_spread() -> None:
    """With tau widened by the spread, the landmark variance grows by (tau_variance x tau)^2:
    a particle 2 m from where a pole would put it pays less than at a tight spread."""
    poles = np.array([[10.0, 3.0]])
    xy = np.array([[0.0, 0.0], [2.0, 0.0]])  # the second particle's detection lands 2 m off
    feet, sigma = np.array([[10.0, 3.0]]), np.array([0.3])
    on, off = MeasureConfig(), MeasureConfig(tau_variance=0.0)
    wide = landmark_loglik(xy, np.zeros(2), feet, sigma, poles, on, spread=8.0)
    plain = landmark_loglik(xy, np.zeros(2), feet, sigma, poles, off, spread=8.0)
    assert wide[0] == plain[0] == 0.0
    tau = on.tau_max_m  # 0.5 x 8 m = 4 m
    var = 0.3**2 + on.map_sigma_m**2
    assert np.isclose(plain[1], -on.landmark_temper * 4.0 / (2 * var))
    assert np.isclose(wide[1], -on.landmark_temper * 4.0 / (2 * (var + (0.25 * tau) ** 2)))
    tight = [landmark_loglik(xy, np.zeros(2), feet, sigma, poles, c, 0.5) for c in (on, off)]
    assert np.array_equal(tight[0], tight[1])  # tau not widened: the term as before


def _from_near_a_dead_end(dead_end_term: bool, steps: int = 40) -> tuple[np.ndarray, list]:
    """The first fix only, 20 m from where the mapped rails end behind the train, no poles:
    the train runs away from the end at 3 m a scan."""
    rmap = RailMap(two_track_edges(-20, 1200), np.zeros((0, 2)), np.zeros((0, 2)))
    f = RailMcl(rmap, FilterConfig(particles=400), MeasureConfig(dead_end_term=dead_end_term), 0)
    f.start(np.array([0.0, 0.0]), 0.5)
    ests = [f.step(3.0, 0.0, 0.0, False, np.zeros((0, 2)), np.zeros(0)) for _ in range(steps)]
    return 3.0 * (np.arange(steps) + 1), ests


def test_particles_held_at_a_dead_end_do_not_outweigh_those_that_follow_the_train() -> None:
    """Half the particles start heading backwards; they reach the end of the map and stop
    there while the odometry says the train moves on: the distance they fall short is weighed
    with the motion noise, so the estimate follows the train, and not the pile at the end."""
    xs, ests = _from_near_a_dead_end(True)
    err = np.array([e.xy[0] for e in ests]) - xs
    assert np.abs(err[10:]).max() < 3.0  # (without the term: 50-140 m behind, at the end)
    assert all(np.cos(e.heading) > 0 for e in ests[10:])  # heading forwards, the train's way
    _, old = _from_near_a_dead_end(False)
    # without it the pile keeps about half the weight, with it a fifth or less (the estimate sat
    # at the map's end until it pooled the heaviest edge and direction, not the heaviest edge's
    # heaviest particle)
    assert max(e.mass for e in old[10:]) < 0.6 and min(e.mass for e in ests[10:]) > 0.75


@pytest.mark.parametrize("weighed", [False, True])
def test_the_start_is_weighed_by_its_fix(weighed: bool) -> None:
    """Particles are drawn within 15 m of the first fix whatever its std (a fix may be worse
    than it says); weighed by it (``start_weighed``, down to ``start_floor``), a fix of 0.1 m
    holds over half the weight within the GNSS term's 2 m, where the drawn spread alone leaves
    a seventh there."""
    rmap, _ = _map()
    errs = []
    for seed in range(5):
        f = RailMcl(rmap, FilterConfig(particles=400, start_weighed=weighed), MeasureConfig(), seed)
        f.start(np.array([300.0, 0.0]), 0.1)
        xy, _ = f.poses()
        w = np.exp(f.logw - f.logw.max())
        near = np.abs(xy[:, 1]) < 1.0  # track 0
        errs.append(abs(float(np.average(xy[near, 0], weights=w[near])) - 300.0))
        close = near & (np.abs(xy[:, 0] - 300.0) < 2.0)
        share = w[close].sum() / w[near].sum()
        assert (share > 0.5) if weighed else (share < 0.25), share
        assert w.min() >= (0.01 - 1e-12 if weighed else 1.0)  # the floor: a far one survives
    assert max(errs) < (1.0 if weighed else 6.0), errs


def test_the_estimate_is_the_heaviest_edge_and_direction() -> None:
    """At the start an edge holds particles heading both ways: 60 % of the weight heading +x
    (spread over 10 m), 40 % heading -x in one heavy particle's neighbourhood. The estimate
    pools the direction that holds most, not the one of the single heaviest particle."""
    rmap, _ = _map()
    f = RailMcl(rmap, FilterConfig(particles=100), MeasureConfig(), seed=0)
    f.start(np.array([300.0, 0.0]), 0.5)
    edge = int(rmap.nearest(np.array([[300.0, 0.0]]))[0][0])
    e, fr, _, _ = rmap.nearest(np.column_stack([np.linspace(295.0, 305.0, 100), np.zeros(100)]))
    assert np.all(e == edge)
    f.edge, f.frac, f.lat = e, fr, np.zeros(100)
    f.dirn = np.where(np.arange(100) < 60, 1, -1).astype(np.int64)
    w = np.where(np.arange(100) < 60, 0.01, 0.0)
    w[60:] = 0.4 / 40 * np.linspace(0.5, 1.5, 40) / np.linspace(0.5, 1.5, 40).mean()
    f.logw, f._cache = np.log(w), None
    est = f.estimate()
    assert abs(est.mass - 0.6) < 1e-6, est.mass
