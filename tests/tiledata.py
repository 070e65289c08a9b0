"""Small synthetic tiles for the tests: a 60 m synthetic tile and a railway-free one.

Generated once per test session (cached); ``tests/conftest.py`` exposes them as fixtures.
"""

from __future__ import annotations

import atexit
import functools
import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from railseg.io.las import read_tile, write_points

#: Test tiles come from a fixed-wing survey without sensor errors, so that a failing stage test
#: points at the stage's logic; realistic figures come from bench/quality/classical.py.
CLEAN = {"survey": "fixed-wing", "ideal": True}
#: ... and without turnouts, parked trains or catenary overlaps (tested in tests/synthetic).
PLAIN = {"turnouts": 0, "parked_trains": 0, "overlap_prob": 0.0, "railway_bridge": False}


def make_small_tile(out: Path) -> dict:
    """A 60 m, two-track synthetic tile: paths, local xyz, truth codes, json, input codes."""
    from synthetic.als import generate_tiles

    truth, inp, js = generate_tiles(
        out, tiles=1, seed=7, size=60, n_tracks=2, progress=False, scene_overrides=PLAIN, **CLEAN
    )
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


def make_sparse_tile(out: Path, density: float = 11.0, seed: int = 401) -> dict:
    """A 100 m straight, flat, one-track tile at a low ALS density (local xyz, json, origin)."""
    from synthetic.als import generate_tiles

    flat = {"curve_prob": 0.0, "max_grade": 0.0}
    truth, _, js = generate_tiles(
        out, tiles=1, seed=seed, size=100, n_tracks=1, density=density, progress=False,
        ground_preclassified=True, corridor_overrides=flat, scene_overrides=PLAIN, **CLEAN,
    )  # fmt: skip
    t = read_tile(truth)
    return {"xyz": t.local_xyz(), "meta": json.loads(Path(js).read_text()), "origin": t.origin}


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


@functools.cache
def _workdir() -> Path:
    d = Path(tempfile.mkdtemp(prefix="railseg-rails-"))
    atexit.register(shutil.rmtree, d, True)
    return d


@functools.cache
def small_tile_data() -> dict:
    """The small tile, generated once per session."""
    (_workdir() / "als").mkdir(exist_ok=True)
    return make_small_tile(_workdir() / "als")


@functools.cache
def sparse_tile_data() -> dict:
    """The low-density tile, generated once per session."""
    (_workdir() / "sparse").mkdir(exist_ok=True)
    return make_sparse_tile(_workdir() / "sparse")


@functools.cache
def no_railway_path() -> Path:
    return write_no_railway(_workdir() / "flat.laz")
