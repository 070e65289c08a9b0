"""The own track's bend seen by the LiDAR against the map (railseg.localization.bend).

Detector: the synthetic scans of test_loc_tracks_seen (rails of the own track and a neighbour
4.5 m away, ballast, a ridge), straight and bent along y = x^2 / (2 R). Map: two concentric
arcs 4.5 m apart. Filter: a train standing on the inner arc heading forwards, fixes biased
3.5 m towards the outer one (station multipath), the neighbour seen on its side: the other
track heading backwards sees it there too, and only the bend tells them apart.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from test_loc_tracks_seen import GAP, _scan

from railseg.localization.bend import Bend, BendConfig, bend_loglik, detect_bend, map_bend
from railseg.localization.mcl import FilterConfig, RailMcl
from railseg.localization.measure import MeasureConfig
from railseg.localization.railgraph import Edge
from railseg.localization.railmap import RailMap
from railseg.localization.tracks_seen import TracksSeenConfig

RADIUS = 800.0  # m, the inner track's radius


def test_detector_measures_the_bend() -> None:
    rng, cfg = np.random.default_rng(0), BendConfig()
    for radius in (0.0, 300.0, -300.0, 1000.0, -3000.0):
        bend = detect_bend(_scan(rng, -GAP, radius), cfg)
        want = 0.0 if radius == 0 else 1.0 / (2.0 * radius)
        assert bend is not None and abs(bend.c - want) < 2e-5, (radius, bend)
        assert bend.se < 1e-5 and bend.x1 - bend.x0 > 30.0
    assert detect_bend(np.zeros((0, 4)), cfg) is None
    holed = _scan(rng, -GAP, 1000.0)
    holed[::50, 2] = np.nan  # invalid returns: the fit of the rest
    bend = detect_bend(holed, cfg)
    assert bend is not None and abs(bend.c - 5e-4) < 2e-5, bend
    flat = _scan(rng, None)
    flat = flat[np.abs(flat[:, 2] - flat[:, 2].min()) < 0.1]  # ballast only, no rail heads
    assert detect_bend(flat, cfg) is None


def _arcs() -> RailMap:
    """Two arcs about (0, RADIUS), from -200 m to 600 m along the inner one (1 m vertices):
    track 0 (inner) through the origin heading +x, track 1 GAP outside it."""
    edges = []
    for i, r in enumerate((RADIUS, RADIUS + GAP)):
        a = np.arange(-200.0, 600.0, 1.0) / RADIUS
        xy = np.column_stack([r * np.sin(a), RADIUS - r * np.cos(a)])
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))]
        edges.append(Edge(xy, s, 10 * i, 10 * i + 1, i + 1))
    return RailMap(edges, np.zeros((0, 2)), np.zeros((0, 2)))


def test_map_bend_turns_with_the_direction_of_travel() -> None:
    rmap = _arcs()
    edge, frac, _, _ = rmap.nearest(np.array([[0.0, 0.0], [0.0, -GAP]]))
    edge, frac = np.r_[edge, edge], np.r_[frac, frac]
    dirn = np.array([1, 1, -1, -1])
    h = rmap.pose(edge, frac, dirn)[1]
    c = map_bend(rmap, edge, frac, dirn, h, 3.0, 40.0)
    inner, outer = 1.0 / (2 * RADIUS), 1.0 / (2 * (RADIUS + GAP))
    assert np.allclose(c, [inner, outer, -inner, -outer], rtol=0.02), c
    seen = Bend(inner, 1e-6, 3.0, 40.0)
    ll = bend_loglik(rmap, edge, frac, dirn, h, seen, BendConfig(weight=0.5))
    assert ll[0] > -0.01 and ll[1] > -0.5  # forwards on either track: the same bend
    assert np.allclose(ll[2:], -0.5 * BendConfig().cap ** 2 / 2)  # backwards: capped
    assert np.all(bend_loglik(rmap, edge, frac, dirn, h, seen, BendConfig(weight=0)) == 0)  # off
    beside = RailMap(rmap.edges, np.zeros((0, 2)), np.array([[60.0, 0.0]]))  # a switch 60 m on
    assert np.all(bend_loglik(beside, edge, frac, dirn, h, seen, BendConfig(weight=0.5)) == 0)
    assert np.all(bend_loglik(rmap, edge, frac, dirn, h, None, BendConfig(weight=0.5)) == 0)


def _wrong(bend_on: bool, seed: int, scene_full_m: float) -> np.ndarray:
    """Per scan, on the wrong track or heading the wrong way: 40 scans standing, then 0.1 m
    a scan; fixes at 1 Hz reporting 0.5 m but 3.5 m towards the outer track."""
    rmap = _arcs()
    rng = np.random.default_rng(seed + 10)
    f = RailMcl(
        rmap,
        FilterConfig(particles=400, hop_flip=0.5),
        MeasureConfig(scene_full_m=scene_full_m),
        seed,
        TracksSeenConfig(weight=0.3),
        BendConfig(weight=0.3 if bend_on else 0.0),
    )
    bias = np.array([0.0, -3.5])
    f.start(bias + rng.normal(0.0, 0.3, 2), 0.5)
    s, wrong = 0.0, []
    for k in range(1, 121):
        dx = 0.0 if k <= 40 else 0.1
        s += dx
        a = s / RADIUS
        xy = np.array([RADIUS * np.sin(a), RADIUS - RADIUS * np.cos(a)])
        fix = (xy + bias + rng.normal(0.0, 0.3, 2), 0.5) if k % 10 == 0 else None
        seen = np.array([-GAP + rng.normal(0.0, 0.05)])  # the outer track on the right
        bend = Bend(1.0 / (2 * RADIUS) + rng.normal(0.0, 2e-5), 5e-6, 3.0, 40.0)
        est = f.step(dx, 0.0, dx / RADIUS, False, np.zeros((0, 2)), np.zeros(0), fix, seen,
                     bend)  # fmt: skip
        wrong.append(est.edge != 0 or np.cos(est.heading - a) < 0)
    return np.array(wrong)


def test_bend_tells_the_twin_from_the_truth_at_a_standstill() -> None:
    """Every scan's view counted in full (``scene_full_m: 0``), the bend outweighs the biased
    fixes while standing; without it the filter takes the twin and keeps it."""
    for seed in (0, 1):
        assert _wrong(False, seed, 0.0).mean() > 0.3  # the twin: other track, heading backwards
        assert _wrong(True, seed, 0.0).mean() < 0.05


def test_the_bend_seen_once_while_standing_decides_once_moving() -> None:
    """With the scene weighed by the motion (``scene_full_m`` 1 m) a standing train's view
    counts once, as one view of the bend against the fixes' shared bias: undecided while it
    stands, right from about 3 m on."""
    for seed in (0, 1):
        assert not _wrong(True, seed, 1.0)[70:].any()


@settings(max_examples=40, deadline=None)
@given(
    arrays(np.float32, st.tuples(st.integers(0, 400), st.just(4)),
           elements=st.floats(-60, 60, width=32) | st.sampled_from([np.nan, np.inf])),
)  # fmt: skip
def test_detector_never_fails_on_odd_scans(pts: np.ndarray) -> None:
    bend = detect_bend(pts.astype(np.float64), BendConfig(min_points=5, min_reach_m=1.0))
    assert bend is None or (np.isfinite(bend.c) and np.isfinite(bend.se) and bend.x1 >= bend.x0)
