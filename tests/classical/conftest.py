"""Session fixtures for the classical tests: one small synthetic tile and a railway-free tile."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import railseg.config  # noqa: F401  (settings before the classical package)
from railseg.io.las import read_tile, write_points


def make_small_tile(out: Path) -> dict:
    """A 60 m, two-track synthetic tile: paths, local xyz, truth codes, json, input codes."""
    from synthetic.als import generate_tiles

    truth, inp, js = generate_tiles(out, tiles=1, seed=7, size=60, n_tracks=2, progress=False)
    t = read_tile(truth)
    return {
        "dir": out,
        "truth": truth,
        "input": inp,
        "meta": json.loads(Path(js).read_text()),
        "origin": t.origin,
        "xyz": t.local_xyz(),
        "codes": t.classification,
        "input_codes": read_tile(inp).classification,
    }


def flat_ground(n: int = 40_000, seed: int = 0) -> np.ndarray:
    """Rough flat terrain with a few shrubs: no railway (world coordinates)."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 50, (n, 2))
    z = 3.0 + 0.02 * xy[:, 0] + rng.normal(0, 0.03, n)
    shrub = rng.random(n) < 0.05
    z[shrub] += rng.uniform(0.2, 2.0, shrub.sum())
    return np.column_stack([xy, z]) + [85000.0, 446000.0, 0.0]


def write_no_railway(path: Path) -> Path:
    xyz = flat_ground()
    write_points(path, xyz, classification=np.ones(len(xyz), np.uint8))
    return path


@pytest.fixture(scope="session")
def small_tile(tmp_path_factory) -> dict:
    return make_small_tile(tmp_path_factory.mktemp("als"))


@pytest.fixture(scope="session")
def no_railway_tile(tmp_path_factory) -> Path:
    return write_no_railway(tmp_path_factory.mktemp("flat") / "flat.laz")
