"""The block index is the same whether its points are handled in one chunk or many."""

from __future__ import annotations

import numpy as np

from railseg.net import blocks


def test_block_index_is_independent_of_the_chunk_size(monkeypatch):
    rng = np.random.default_rng(4)
    xyz = rng.uniform(0, 230, (20_000, 3)).astype(np.float32)
    one = blocks.block_index(xyz, 45.0, 2.5)
    monkeypatch.setattr(blocks, "CHUNK", 777)
    many = blocks.block_index(xyz, 45.0, 2.5)
    assert np.array_equal(one.index, many.index) and np.array_equal(one.starts, many.starts)
    seen = np.bincount(many.index, minlength=len(xyz))
    assert seen.min() >= 1  # every point is in its own block


def test_a_shifted_grid_starts_below_the_points():
    rng = np.random.default_rng(5)
    xyz = rng.uniform(0, 120, (5_000, 3))
    lo = xyz[:, :2].min(0)
    got = blocks.block_index(xyz, 45.0, 2.5, shift=22.5)
    # the same squares as an unshifted grid whose least point lies 22.5 m lower: blocks are
    # numbered alike, and each holds the same real points
    dummy = np.vstack([xyz, [lo[0] - 22.5, lo[1] - 22.5, 0.0]])
    ref = blocks.block_index(dummy, 45.0, 2.5)
    ref_blocks = [b[b < len(xyz)] for b in (ref[k] for k in range(len(ref)))]
    assert [list(got[k]) for k in range(len(got))] == [list(b) for b in ref_blocks if len(b)]
    unshifted = blocks.block_index(xyz, 45.0, 2.5)
    assert len(got) != len(unshifted) or not np.array_equal(got.index, unshifted.index)
