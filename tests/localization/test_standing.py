"""A standing train sees one scene: the scene terms weigh by the motion (``scene_full_m``)."""

from __future__ import annotations

import numpy as np
import pytest
from loc_trips import TRACKS_Y, two_track_edges

from railseg.localization.mcl import FilterConfig, RailMcl
from railseg.localization.measure import MeasureConfig
from railseg.localization.railmap import RailMap
from railseg.localization.scene import scene_weight

GAP = TRACKS_Y[1] - TRACKS_Y[0]


def test_the_scene_weighs_by_the_motion_of_the_scan() -> None:
    assert scene_weight(0.0, 2.0, first=True) == 1.0  # the first scan: nothing seen before
    got = [scene_weight(d, 2.0, first=False) for d in (0.0, 0.5, -1.0, 2.0, 5.0)]
    assert got == [0.0, 0.25, 0.5, 1.0, 1.0]
    assert scene_weight(0.0, 0.0, first=False) == 1.0  # off: every scan in full


def _second_standing_scan(scene_full_m: float) -> tuple[float, RailMcl]:
    """How far apart (nats) a second scan, standing and seeing the same pole, moves the
    particles' weights."""
    rmap = RailMap(two_track_edges(-200, 200), np.array([[0.0, 5.0]]), np.zeros((0, 2)))
    cfg = FilterConfig(particles=50, hop_fraction=0.0, reseed_fraction=0.0)
    f = RailMcl(rmap, cfg, MeasureConfig(scene_full_m=scene_full_m))
    f.start(np.zeros(2), 0.5)
    feet, sigma = np.array([[0.0, 5.0]]), np.array([0.2])
    f.step(0.0, 0.0, 0.0, False, feet, sigma)
    before = f.logw.copy()
    f.step(0.0, 0.0, 0.0, False, feet, sigma)
    return float(np.ptp(f.logw - before)), f


def test_the_filter_weighs_a_standing_scan_by_its_motion() -> None:
    """Standing still after the first scan, the scene no longer moves the weights: only the
    motion terms of a zero step do (hundredths); counted in full, the pole seen again moves
    them by the nats it did the first time."""
    standing, f = _second_standing_scan(1.0)
    assert f.view is not None and f.view.feet.shape == (1, 2)
    full, _ = _second_standing_scan(0.0)
    assert standing < 0.1 < 1.0 < full, (standing, full)


def _stand(scene_full_m: float, seed: int, scans: int = 300) -> tuple[int, int]:
    """A train standing 30 s on track 0 heading +x at x = 0, every fix (1 Hz, 0.3 m) on it.
    The one pole it sees, 6.7 m to its left, is mapped 1.6 m off, and a map pole lies where
    the same detection falls for the twin hypothesis (track 1 heading -x: 2.7 m right of
    track 0, 0.3 m along). Returns the last estimate's (edge, direction)."""
    poles = np.array([[0.0, 6.7 - 1.6], [0.3, TRACKS_Y[0] - (6.7 - GAP)]])
    rmap = RailMap(two_track_edges(-200, 200), poles, np.zeros((0, 2)))
    mcfg = MeasureConfig(scene_full_m=scene_full_m)
    f = RailMcl(rmap, FilterConfig(particles=400), mcfg, seed=seed)
    rng = np.random.default_rng(seed + 100)
    f.start(np.array([0.0, 0.0]), 0.3)
    for k in range(scans):
        feet = np.array([[0.0, 6.7]]) + rng.normal(0.0, 0.05, (1, 2))
        fix = (rng.normal(0.0, 0.3, 2), 0.3) if k % 10 == 9 else None
        est = f.step(rng.normal(0.0, 0.003), 0.0, 0.0, False, feet, np.array([0.2]), fix)
    top = np.argmax(f.logw)
    return est.edge, int(f.dirn[top])


@pytest.mark.parametrize("seed", [0, 1])
def test_a_standing_train_does_not_count_one_view_of_a_misplaced_pole_again_and_again(
    seed: int,
) -> None:
    """Each scan's view of the misplaced pole costs the right hypothesis 1.8 nats that the twin
    does not pay; counted once per scan it outweighs the fixes (2 nats a second) and the filter
    stands on the other track (the control). Counted once, the fixes hold it."""
    right = _stand(1.0, seed)
    assert right == (0, 1), right
    assert _stand(0.0, seed) == (1, -1)  # the control, counted every scan: the twin
