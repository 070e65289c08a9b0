"""A hidden neighbour track is held (tracks_seen.hold_m), and hops reverse only while standing
(filter.flip_below_m).

Map: two straight parallel tracks 4.5 m apart (track 0 at y = 0, track 1 at y = 4.5, both
drawn +x). The dev stop of seed 421 lost the seen neighbour for 4 s behind a passing train while
the fixes leaned to the other track; here the neighbour is seen for 10 scans, then hidden for
the rest of the run, while the fixes sit 3.5 m towards track 1.
"""

from __future__ import annotations

import numpy as np
from loc_trips import two_track_edges

from railseg.localization.mcl import FilterConfig, RailMcl
from railseg.localization.measure import MeasureConfig
from railseg.localization.railmap import RailMap
from railseg.localization.tracks_seen import SeenHold, TracksSeenConfig

GAP = 4.5


def _map() -> RailMap:
    edges = two_track_edges(-300, 700)
    return RailMap(edges, np.zeros((0, 2)), np.zeros((0, 2)))


def test_hold_fills_a_missed_side_until_the_train_has_moved_hold_m() -> None:
    hold = SeenHold(TracksSeenConfig(hold_m=10.0))
    assert list(hold.fill(np.array([GAP]), 0.0)) == [GAP]
    assert list(hold.fill(np.zeros(0), 0.0)) == [GAP]  # standing: still there
    assert list(hold.fill(np.zeros(0), 6.0)) == [GAP]  # 6 m since
    assert list(hold.fill(np.zeros(0), 6.0)) == []  # 12 m since: gone
    assert list(hold.fill(np.array([-4.0]), 1.0)) == [-4.0]  # the other side, seen now
    got = hold.fill(np.array([4.8]), 1.0)  # both sides: the seen one as seen, the other held
    assert list(got) == [4.8, -4.0]
    off = SeenHold(TracksSeenConfig(hold_m=0.0))
    off.fill(np.array([GAP]), 0.0)
    assert len(off.fill(np.zeros(0), 0.0)) == 0  # 0: nothing held


def _run(hold_m: float, seed: int = 0, steps: int = 150) -> float:
    """Share of the last 100 scans on track 1: the train leaves track 0 at 0.2 m per scan, the
    neighbour (left, +4.5 m) is seen in the first 10 scans only, fixes at 1 Hz lean 3.5 m to
    track 1 while reporting 0.5 m."""
    rng = np.random.default_rng(3)
    tcfg = TracksSeenConfig(weight=0.3, hold_m=hold_m)
    mcfg = MeasureConfig(scene_full_m=0.0)  # every scan in full: the hold alone at work
    f = RailMcl(_map(), FilterConfig(particles=400, hop_flip=0.5), mcfg, seed, tcfg)
    bias = np.array([0.0, 3.5])
    f.start(bias + rng.normal(0.0, 0.3, 2), 0.5)
    x, wrong = 0.0, []
    for k in range(1, steps + 1):
        x += 0.2
        fix = (np.array([x, 0.0]) + bias + rng.normal(0.0, 0.3, 2), 0.5) if k % 10 == 0 else None
        seen = np.array([GAP + rng.normal(0.0, 0.05)]) if k <= 10 else np.zeros(0)
        est = f.step(0.2 + rng.normal(0.0, 0.005), 0.0, 0.0, False, np.zeros((0, 2)),
                     np.zeros(0), fix, seen)  # fmt: skip
        wrong.append(est.edge != 0)
    return float(np.mean(wrong[-100:]))


def test_a_held_neighbour_keeps_the_track_while_it_is_hidden() -> None:
    for seed in (0, 1):
        assert _run(0.0, seed) > 0.5  # not held: the fixes take the filter across
        assert _run(60.0, seed) == 0.0  # held for 60 m (30 m travelled here)


def _reversed_hops(dx: float) -> int:
    """Particles all on track 0 heading +x, every one offered a hop that always reverses: how
    many end up on track 1 heading the other way after one scan of motion ``dx``."""
    cfg = FilterConfig(particles=200, hop_fraction=1.0, hop_flip=1.0, flip_below_m=0.05)
    f = RailMcl(_map(), cfg, MeasureConfig(), 0)
    f.start(np.array([100.0, 0.0]), 0.5)
    f.edge[:], f.frac[:], f.dirn[:], f._cache = 0, 0.1, 1, None
    f.step(dx, 0.0, 0.0, False, np.zeros((0, 2)), np.zeros(0))
    return int(((f.edge == 1) & (f.dirn == -1)).sum())


def test_hops_reverse_the_direction_only_while_standing() -> None:
    assert _reversed_hops(0.0) > 50  # standing: the twin, the other track backwards, is offered
    assert _reversed_hops(0.01) > 50
    assert _reversed_hops(0.5) == 0  # moving: hops keep the direction
