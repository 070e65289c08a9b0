"""Seed 000 variant: its coarse bands, rail rule and RANSAC, on a corridor it was built for."""

from __future__ import annotations

import numpy as np

from railseg import classes
from railseg.classical import classify
from railseg.classical.config import ClassicalConfig
from railseg.classical.seed import (
    SeedConfig,
    classify_seed,
    coarse_seed,
    corridor_crop,
    ransac_lines,
    seed_rails,
)


def _straight_corridor(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Flat straight track along x (the seed's setting): ballast, two rails, a contact wire."""
    rng = np.random.default_rng(seed)
    n = 60_000
    x, y = rng.uniform(0, 100, n), rng.uniform(-4, 4, n)
    z = rng.normal(0, 0.01, n)
    rail = np.abs(np.abs(y) - 0.7535) < 0.036
    z[rail] += 0.17
    wire_x = np.linspace(0, 100, 400)
    wire = np.column_stack([wire_x, np.zeros(400), 6.7 + 1e-4 * (wire_x - 50) ** 2])
    xyz = np.concatenate([np.column_stack([x, y, z]), wire])
    truth = np.concatenate([np.where(rail, classes.RAIL, 0), np.full(400, classes.CONTACT_WIRE)])
    return xyz, truth


def test_coarse_bands_from_the_median():
    xyz, _ = _straight_corridor()
    bed, contact, catenary = coarse_seed(xyz, np.ones(len(xyz)), SeedConfig())
    assert bed[:60_000].mean() > 0.99 and contact[60_000:].mean() > 0.9
    assert not catenary[:60_000].any()


def test_ransac_is_seeded():
    p = np.random.default_rng(1).uniform(0, 10, (500, 3))
    p[:200, 1:] = 0.0
    a = ransac_lines(p, SeedConfig(min_line_points=50), np.random.default_rng(3))
    b = ransac_lines(p, SeedConfig(min_line_points=50), np.random.default_rng(3))
    assert len(a) >= 1 and all(np.array_equal(u, v) for u, v in zip(a, b, strict=True))
    assert np.isin(np.arange(200), a[0]).mean() > 0.95


def test_seed_finds_straight_rails_and_contact_wire():
    xyz, truth = _straight_corridor()
    bed, _, _ = coarse_seed(xyz, np.ones(len(xyz)), SeedConfig())
    rails = seed_rails(xyz, bed, SeedConfig(), seed=0, gauge=1.435)
    t = truth == classes.RAIL
    assert (rails & t).sum() / max((rails | t).sum(), 1) > 0.3
    idx, probs = classify_seed(xyz, np.ones(len(xyz)), SeedConfig(), gauge=1.435, seed=0)
    assert (idx[truth == classes.CONTACT_WIRE] == classes.CONTACT_WIRE).mean() > 0.9
    assert probs.shape == (len(xyz), classes.NUM_CLASSES)
    assert not (idx == classes.CATENARY_WIRE).any()  # the seed has no catenary rule


def _corridor(curved: bool, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 100 m corridor (ballast ±4 m, two rails, a contact wire) and a decoy track 20 m aside.

    Straight and flat, or an arc of R 300 m on a 2 % grade. Returns xyz, truth indices and the
    axis polyline of the main track (what a person cropping by hand would draw).
    """
    rng = np.random.default_rng(seed)
    radius, grade = (300.0, 0.02) if curved else (np.inf, 0.0)

    def place(s: np.ndarray, t: np.ndarray, h: np.ndarray) -> np.ndarray:
        a = s / radius
        cx, cy = (radius * np.sin(a), radius * (1 - np.cos(a))) if curved else (s, 0 * s)
        return np.column_stack([cx - t * np.sin(a), cy + t * np.cos(a), h + grade * s])

    n = 60_000
    s, t = rng.uniform(0, 100, n), rng.uniform(-4, 4, n)
    t = np.where(rng.random(n) < 0.5, t, t + 20.0)  # half of the points on the decoy track
    h = rng.normal(0, 0.01, n)
    rail = np.abs(np.abs(t - np.where(t > 10, 20.0, 0.0)) - 0.7535) < 0.036
    h[rail] += 0.17
    sw = np.linspace(0, 100, 400)
    wire = place(sw, np.zeros(400), 6.7 + 1e-4 * (sw - 50) ** 2)
    xyz = np.concatenate([place(s, t, h), wire])
    truth = np.concatenate([np.where(rail, classes.RAIL, 0), np.full(400, classes.CONTACT_WIRE)])
    sa = np.linspace(-10, 110, 25)
    return xyz, truth.astype(np.uint8), place(sa, np.zeros(25), np.zeros(25))


def _iou(pred: np.ndarray, truth: np.ndarray, k: int) -> float:
    a, b = pred == k, truth == k
    return float((a & b).sum() / max((a | b).sum(), 1))


def test_corridor_crop_labels_nothing_outside():
    xyz, truth, axis = _corridor(curved=False)
    cfg = ClassicalConfig(variant="seed")
    keep = corridor_crop(xyz[:, :2], [axis], cfg.seed_method.corridor_crop_m)
    assert keep[:60_000].sum() < 0.6 * 60_000 and keep[60_000:].all()
    idx, _ = classify(xyz, np.ones(len(xyz)), cfg, corridor=[axis])
    assert not idx[~keep].any()
    whole, _ = classify(xyz, np.ones(len(xyz)), cfg)  # no crop: the decoy track is labelled too
    assert (whole[~keep] == classes.RAIL).any()


def test_cropped_seed_straight_beats_curved_graded():
    cfg = ClassicalConfig(variant="seed")
    iou = {}
    for curved in (False, True):
        xyz, truth, axis = _corridor(curved)
        idx, _ = classify(xyz, np.ones(len(xyz)), cfg, corridor=[axis])
        iou[curved] = (_iou(idx, truth, classes.RAIL), _iou(idx, truth, classes.CONTACT_WIRE))
    (rail_s, wire_s), (rail_c, _) = iou[False], iou[True]
    assert 0.0 < rail_s <= 1.0 and 0.0 < wire_s <= 1.0
    assert rail_c < 0.5 * rail_s, iou  # the seed's own limit (its section 8.2): curves, grades
