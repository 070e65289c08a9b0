"""The neighbour track the LiDAR sees (railseg.localization.tracks_seen) and its filter term.

Detector: a synthetic scan in the sensor frame (3.8 m above the rails): rough ballast, the own
track's rail heads at +-0.754 m, the other track's 4.5 m to one side, a 0.6 m wide ridge 0.2 m
high (a cable trough) on the other side as a distractor; straight and on a 300 m curve.
Filter: two parallel tracks 4.5 m apart, the train on track 0 heading +x, fixes biased 3.5 m
towards track 1 for the whole run (station multipath): GNSS alone puts the filter on track 1,
the seen neighbour keeps it on track 0.
"""

from __future__ import annotations

import numpy as np
from loc_trips import two_track_edges

from railseg.localization.mcl import FilterConfig, RailMcl
from railseg.localization.measure import MeasureConfig
from railseg.localization.railmap import RailMap
from railseg.localization.tracks_seen import TracksSeenConfig, seen_loglik, tracks_in_view

HALF = 0.7535  # half the distance of the rail heads (m)
GAP = 4.5  # m between the tracks
RAIL_Z = -3.8  # rail top below the sensor (m)


def _scan(rng: np.random.Generator, neighbour: float | None = -GAP, radius: float = 0.0,
          ) -> np.ndarray:  # fmt: skip
    """(N, 4) points: ballast 0.17 m below the rail tops, rails of the own track and of a
    neighbour at ``neighbour`` (m, left positive; None: no neighbour), a ridge 2.2-2.8 m to
    the other side; all bent along ``y = x^2 / (2 radius)`` when ``radius``."""
    gx, gy = np.meshgrid(np.arange(-35.0, 35.0, 0.12), np.arange(-11.0, 11.0, 0.12))
    gx, gy = gx.ravel(), gy.ravel()
    away = -np.sign(neighbour) if neighbour else 1.0
    ridge = (away * gy > 2.2) & (away * gy < 2.8)
    gz = RAIL_Z - 0.17 + rng.normal(0.0, 0.02, gx.size) + np.where(ridge, 0.2, 0.0)
    centres = [0.0] + ([] if neighbour is None else [neighbour])
    rails = []
    for c in centres:
        for side in (-HALF, HALF):
            x = np.arange(-35.0, 35.0, 0.04)
            y = c + side + rng.uniform(-0.035, 0.035, x.size)
            rails.append(np.column_stack([x, y, RAIL_Z + rng.normal(0.0, 0.01, x.size)]))
    pts = np.vstack([np.column_stack([gx, gy, gz])] + rails)
    if radius:
        pts[:, 1] += pts[:, 0] ** 2 / (2.0 * radius)
    return np.column_stack([pts, np.zeros(len(pts))])


def test_detector_finds_the_neighbour_on_its_side() -> None:
    cfg = TracksSeenConfig()
    rng = np.random.default_rng(0)
    for radius in (0.0, 300.0, -300.0):
        seen = tracks_in_view(_scan(rng, -GAP, radius), cfg)
        assert len(seen.offsets) == 1, (radius, seen)
        assert abs(seen.offsets[0] + GAP) < 0.15, (radius, seen)
        assert seen.own_score >= cfg.min_score
    left = tracks_in_view(_scan(rng, 5.0), cfg)
    assert len(left.offsets) == 1 and abs(left.offsets[0] - 5.0) < 0.15


def test_detector_sees_no_neighbour_on_single_track() -> None:
    seen = tracks_in_view(_scan(np.random.default_rng(1), None), TracksSeenConfig())
    assert len(seen.offsets) == 0, seen
    assert len(tracks_in_view(np.zeros((0, 4)), TracksSeenConfig()).offsets) == 0


def _map() -> RailMap:
    edges = two_track_edges(-300, 700)
    return RailMap(edges, np.zeros((0, 2)), np.zeros((0, 2)))


def test_loglik_rewards_the_track_whose_neighbour_is_seen() -> None:
    rmap, cfg = _map(), TracksSeenConfig(weight=0.3)
    xy = np.array([[50.0, 0.0], [50.0, GAP], [50.0, 0.0], [50.0, GAP]])
    h = np.array([0.0, 0.0, np.pi, np.pi])
    ll = seen_loglik(rmap, xy, h, np.array([GAP]), cfg)  # neighbour seen on the left
    cap = -cfg.weight * cfg.cap_m**2 / (2 * cfg.sigma_m**2)
    assert ll[0] > -1e-6 and ll[3] > -1e-6  # track 0 forwards, or track 1 backwards
    assert np.allclose(ll[[1, 2]], cap)  # the others: bounded by the cap
    assert np.all(seen_loglik(rmap, xy, h, np.zeros(0), cfg) == 0)
    assert np.all(seen_loglik(rmap, xy, h, np.array([GAP]), TracksSeenConfig(weight=0)) == 0)  # off


def _run(seen_on: bool, seed: int = 0, steps: int = 300) -> np.ndarray:
    """Share of scans on the wrong track (track 1) over the last 200 scans: the train runs at
    5 m/s on track 0, fixes at 1 Hz reporting 0.5 m but 3.5 m towards track 1."""
    rmap = _map()
    rng = np.random.default_rng(7)
    tcfg = TracksSeenConfig(weight=0.3 if seen_on else 0.0)
    fcfg = FilterConfig(particles=400, hop_flip=0.5 if seen_on else 0.0)
    f = RailMcl(rmap, fcfg, MeasureConfig(), seed, tcfg)
    bias = np.array([0.0, 3.5])
    f.start(bias + rng.normal(0.0, 0.3, 2), 0.5)
    x, wrong = 0.0, []
    for k in range(1, steps + 1):
        x += 0.5
        fix = (np.array([x, 0.0]) + bias + rng.normal(0.0, 0.3, 2), 0.5) if k % 10 == 0 else None
        seen = np.array([GAP + rng.normal(0.0, 0.05)]) if k % 3 else np.zeros(0)  # some missed
        est = f.step(0.5 + rng.normal(0.0, 0.01), 0.0, 0.0, False, np.zeros((0, 2)), np.zeros(0),
                     fix, seen)  # fmt: skip
        wrong.append(est.edge != 0)
    return np.mean(wrong[-200:])


def test_seen_neighbour_keeps_the_right_track_against_biased_gnss() -> None:
    for seed in (0, 1):
        assert _run(False, seed) > 0.5  # GNSS alone: the track the fixes lean to
        assert _run(True, seed) == 0.0
