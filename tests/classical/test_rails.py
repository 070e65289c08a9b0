"""Rails: candidates, tracker on curves, detection at any heading, labelling."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from tiledata import flat_ground, sparse_tile_data

from railseg.classical.corridor import Corridor
from railseg.classical.rails import detect_tracks, label_rails
from railseg.classical.rails_config import RailsConfig
from railseg.classical.tracks import Track, resample, tracks_from_truth

HALF_SPAN = RailsConfig().half_span


def _axis_error(found: list[Track], truth: list[Track], xyz: np.ndarray) -> float:
    """Median distance from truth axis samples inside the tile to the nearest found axis."""
    dets = np.concatenate([resample(t.axis, 0.01) for t in found])
    tree = cKDTree(dets[:, :2])
    lo, hi = xyz[:, :2].min(axis=0) + 3.0, xyz[:, :2].max(axis=0) - 3.0
    samples = np.concatenate([resample(t.axis, 0.5)[:, :2] for t in truth])
    inside = samples[np.all((samples > lo) & (samples < hi), axis=1)]
    return float(np.median(tree.query(inside)[0]))


def _curved_corridor(radius: float, grade: float, heading: float, seed: int = 0) -> np.ndarray:
    """Points of a curved, graded track (rail heads + ballast) on an arc of ``radius``."""
    rng = np.random.default_rng(seed)
    s = rng.uniform(0, 80, 40_000)
    lat = rng.uniform(-3, 3, len(s))
    head = np.abs(np.abs(lat) - HALF_SPAN) < 0.036
    ang = heading + s / radius
    cx, cy = -radius * np.sin(heading), radius * np.cos(heading)
    r = radius - lat
    x, y = cx + r * np.sin(ang), cy - r * np.cos(ang)
    z = grade * s - 0.2 + rng.normal(0, 0.015, len(s)) + np.where(head, 0.2, 0.0)
    return np.column_stack([x, y, z])


def test_tracker_follows_curve_and_grade():
    xyz = _curved_corridor(radius=300.0, grade=0.025, heading=0.7)
    tracks = detect_tracks(xyz, RailsConfig())
    assert len(tracks) == 1
    t = tracks[0]
    assert t.length > 70
    # the found axis stays on the arc (radius 300 around the centre) within 2 cm
    c = np.array([-300 * np.sin(0.7), 300 * np.cos(0.7)])
    r = np.linalg.norm(t.axis[:, :2] - c, axis=1)
    assert np.abs(r - 300.0).max() < 0.02


def test_detects_every_track_of_a_tile(small_tile):
    found = detect_tracks(small_tile["xyz"].astype(np.float64), RailsConfig())
    truth = tracks_from_truth(small_tile["meta"], small_tile["origin"])
    assert len(found) == len(truth)
    assert _axis_error(found, truth, small_tile["xyz"]) < 0.03


def test_finds_rails_at_low_density():
    """~11 pts/m2 (the low end of ALS): the count thresholds scale with the tile's density."""
    tile = sparse_tile_data()
    xyz = tile["xyz"].astype(np.float64)
    found = detect_tracks(xyz, RailsConfig())
    truth = tracks_from_truth(tile["meta"], tile["origin"])
    assert len(found) == len(truth) == 1
    assert found[0].length > 60
    assert _axis_error(found, truth, xyz) < 0.03


def test_any_heading_without_rotation(small_tile):
    xyz = small_tile["xyz"].astype(np.float64)
    a = np.radians(37.0)
    rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    found = detect_tracks(xyz @ rot.T, RailsConfig())
    truth = tracks_from_truth(small_tile["meta"], small_tile["origin"])
    for t in truth:
        t.axis = t.axis @ rot.T
    assert len(found) == len(truth)
    assert _axis_error(found, truth, xyz @ rot.T) < 0.03


def test_labels_cover_head_web_and_foot(small_tile):
    xyz = small_tile["xyz"].astype(np.float64)
    cfg = RailsConfig()
    mask, conf = label_rails(xyz, Corridor.build(xyz, detect_tracks(xyz, cfg)), cfg)
    truth = small_tile["codes"] == 10
    iou = (mask & truth).sum() / (mask | (truth & (small_tile["codes"] != 0))).sum()
    assert iou > 0.8
    assert np.all((conf[mask] > 0) & (conf[mask] <= 1)) and np.all(conf[~mask] == 0)


def test_no_tracks_on_flat_ground():
    xyz = flat_ground() - [85000.0, 446000.0, 0.0]
    assert detect_tracks(xyz, RailsConfig()) == []


def _straight_tracks(axes_x: list[float], seed: int = 0) -> np.ndarray:
    """Rail heads and ballast of straight tracks along y (axes at ``axes_x``), 0-100 m."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(min(axes_x) - 4, max(axes_x) + 4, 60_000)
    y = rng.uniform(0, 100, len(x))
    lat = np.min(np.abs(x[:, None] - np.array(axes_x)), axis=1)
    head = np.abs(lat - HALF_SPAN) < 0.036
    z = -0.2 + rng.normal(0, 0.015, len(x)) + np.where(head, 0.2, 0.0)
    return np.column_stack([x, y, z])


def test_finds_a_track_along_a_seed_block_edge():
    """Two tracks 4 m apart, the second on the edge x = 24 m of the 24 m seed blocks: its two
    rails fall in two blocks of that grid, and the other grid (half a block off) finds it."""
    cfg = RailsConfig()
    xyz = _straight_tracks([20.0, 24.0])
    found = sorted(float(np.median(t.axis[:, 0])) for t in detect_tracks(xyz, cfg))
    assert np.allclose(found, [20.0, 24.0], atol=0.03)
    assert cfg.block == 24.0 and np.floor(xyz[:, 0].min() / cfg.block) == 0  # the edge at 24


def test_a_track_supported_on_under_min_confidence_of_its_length_is_dropped():
    """Rail heads on 6 m of every 20 m: the tracker coasts across the 14 m gaps, and finds
    rails on part of its steps only; with min_confidence above that share the track is dropped."""
    xyz = _straight_tracks([20.0])
    gap = (xyz[:, 1] % 20 > 6) & (np.abs(np.abs(xyz[:, 0] - 20.0) - HALF_SPAN) < 0.036)
    xyz[gap, 2] -= 0.2  # rail heads flattened into the ballast
    (track,) = detect_tracks(xyz, RailsConfig(min_confidence=0.0))
    assert track.length > 50 and track.confidence < 0.8
    assert detect_tracks(xyz, RailsConfig(min_confidence=track.confidence + 0.01)) == []
