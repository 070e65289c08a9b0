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
