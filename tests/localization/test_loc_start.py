"""Start-up at a station stop beside a parallel track, in GNSS multipath.

The train stands on track 0 (y = 0) for 20 s, then leaves slowly. Its fixes (1 Hz, reporting a
std of 0.5 m) first scatter around the truth, then drift across towards track 1 (y = 4.5 m) and
stay 3-5 m off, as multipath at a platform does. One mast beside track 0 is in view at the stop,
detected in every fourth scan: it tells the tracks apart, weakly. The old filter (fixes at their
stated std, hops at full weight) follows the fixes onto track 1; with the fixes' scatter against
the track inflating their cross-track variance, and hops weighted as the improbable track
changes they are (``gnss_scatter_gain`` 32, ``hop_weight`` 0.1; not the defaults, see
bench/results/localization.md: a start whose first fixes point at the other track stays there),
the filter stays on track 0.
"""

from __future__ import annotations

import numpy as np
from loc_trips import two_track_edges

from railseg.localization.mcl import FilterConfig, RailMcl
from railseg.localization.measure import GnssScatter, MeasureConfig
from railseg.localization.railmap import RailMap

GAP = 4.5  # m between the tracks
# the start left unweighed and every scan counted in full: these settings are tried for the
# scatter and hop terms alone (with the start weighed by its fix, one seed of three has 96 % of
# the scans on track 0, not 99 %)
STICKY = dict(filter=FilterConfig(particles=400, hop_weight=0.1, start_weighed=False),
              measure=MeasureConfig(gnss_scatter_gain=32.0, scene_full_m=0.0))  # fmt: skip
STAND = 200  # scans standing (20 s at 10 Hz)


def _map() -> tuple[RailMap, np.ndarray]:
    edges = two_track_edges(-300, 500)
    poles = np.array([[60.0, -3.2], [110.0, -3.2]])  # masts beside track 0, past the platform
    return RailMap(edges, poles, np.zeros((0, 2))), poles


def _fix_error(rng: np.random.Generator, k: int) -> np.ndarray:
    """Along / across error of the fix at scan k: scattering by a metre for 5 s, then 3-5 m
    towards track 1 and 2-3 m along, moving (multipath), until the train is clear at 25 s."""
    t = k / 10.0
    if t < 5.0 or t >= 25.0:
        return rng.normal(0.0, 0.8, 2)
    return np.array([3.0 * np.sin(0.9 * t), 4.0 + 1.5 * np.sin(1.7 * t)]) + rng.normal(0.0, 0.4, 2)


def _run(fcfg: FilterConfig, mcfg: MeasureConfig, seed: int = 0, steps: int = 300) -> list:
    rmap, poles = _map()
    rng = np.random.default_rng(11)
    f = RailMcl(rmap, fcfg, mcfg, seed=seed)
    f.start(np.array([0.0, 0.0]) + _fix_error(rng, 0), 0.5)
    x, wrong = 0.0, []
    for k in range(1, steps + 1):
        v = 0.0 if k <= STAND else min(0.02 * (k - STAND), 1.0)  # m per scan
        x += v
        rel = poles - [x, 0.0]
        rel = rel[(rel[:, 0] > 3.0) & (rel[:, 0] < 50.0)]
        feet = rel + rng.normal(0.0, 0.1, rel.shape)
        fix = None
        if k % 10 == 0:
            fix = (np.array([x, 0.0]) + _fix_error(rng, k), 0.5)
        est = f.step(v + rng.normal(0.0, 0.01), 0.0, 0.0, False, feet, np.full(len(feet), 0.3),
                     fix)  # fmt: skip
        wrong.append(est.edge != 0)
    return wrong


def test_old_filter_follows_the_multipath_onto_the_parallel_track() -> None:
    old_f = FilterConfig(particles=400, hop_weight=1.0)
    # and every scan's view and fix counted in full, as before the scene weighed by the motion
    old_m = MeasureConfig(gnss_scatter_scans=0, scene_full_m=0.0, gnss_still_share=1.0)
    wrong = [np.mean(_run(old_f, old_m, seed)) for seed in range(3)]
    assert min(wrong) > 0.2  # a fifth of the scans or more on track 1, whatever the seed


def test_scatter_and_weighted_hops_keep_the_filter_on_its_track() -> None:
    wrong = [_run(STICKY["filter"], STICKY["measure"], seed) for seed in range(3)]
    assert max(np.mean(w) for w in wrong) < 0.01  # at least 99 % of the scans on track 0


def test_scatter_of_consistent_fixes_adds_nothing_and_of_multipath_adds_metres() -> None:
    cfg = STICKY["measure"]
    rng = np.random.default_rng(2)
    good, bad = GnssScatter(cfg), GnssScatter(cfg)
    for k in range(60):  # 1 m per scan along x, a fix every 10 scans
        for g in (good, bad):
            g.tick()
        if k % 10 == 9:
            truth, est = np.array([k + 1.0, 0.0]), np.array([k + 0.5 + 5 * (k > 30), 4.5])
            e_good = good.extra(truth + 7.0 + rng.normal(0, 0.3, 2), 0.5, est, 0.0)
            e_bad = bad.extra(truth + rng.normal(0, 3.0, 2), 0.5, est, 0.0)
    assert e_good == 0.0  # an offset (or the estimate on the other track) is no scatter
    assert e_bad > cfg.gnss_scatter_gain * 4.0  # > 2 m of excess scatter, times the gain
