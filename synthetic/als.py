"""Synthetic ALS in one import: the survey sampler and the tile writer.

A face only, so that ``from synthetic.als import generate_tiles`` keeps working: the sampler
lives in :mod:`synthetic.als_scan`, the tiles in :mod:`synthetic.tiles` (which imports the
sampler, never this module).
"""

from __future__ import annotations

from synthetic.als_scan import NOISE, ALSParams, sample_als
from synthetic.tiles import generate_tiles, make_tile, write_tile

__all__ = ["NOISE", "ALSParams", "generate_tiles", "make_tile", "sample_als", "write_tile"]
