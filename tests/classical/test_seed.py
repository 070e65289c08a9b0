"""Seed 000 variant: its coarse bands, rail rule and RANSAC, on a corridor it was built for."""

from __future__ import annotations

import numpy as np

from railseg import classes
from railseg.classical.config import ClassicalConfig, SeedConfig
from railseg.classical.seed import classify_seed, coarse_seed, ransac_lines, seed_rails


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
    rails = seed_rails(xyz, bed, SeedConfig(), seed=0)
    t = truth == classes.RAIL
    assert (rails & t).sum() / max((rails | t).sum(), 1) > 0.3
    idx, probs = classify_seed(xyz, np.ones(len(xyz)), ClassicalConfig(variant="seed"))
    assert (idx[truth == classes.CONTACT_WIRE] == classes.CONTACT_WIRE).mean() > 0.9
    assert probs.shape == (len(xyz), classes.NUM_CLASSES)
    assert not (idx == classes.CATENARY_WIRE).any()  # the seed has no catenary rule
