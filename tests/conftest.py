"""Shared fixtures: tiny generated LAS files and synthetic tiles, no network, no GPU.

Test modules import helpers from the plain modules ``lasfiles`` and ``tiledata``, never from
this file.
"""

from __future__ import annotations

from pathlib import Path

import laspy
import pytest
from lasfiles import make_las
from tiledata import no_railway_path, small_tile_data


@pytest.fixture
def las_factory(tmp_path):
    def factory(name: str = "tile.las", **kw) -> tuple[Path, laspy.LasData]:
        path = tmp_path / name
        return path, make_las(path, **kw)

    return factory


@pytest.fixture
def small_tile() -> dict:
    """A 60 m two-track synthetic tile (generated once per session; treat it as read-only)."""
    return small_tile_data()


@pytest.fixture
def no_railway_tile() -> Path:
    """A LAZ file of rough terrain and shrubs with no railway."""
    return no_railway_path()
