"""COPC input (a real file from laspy's test data): read as LAZ 1.4, written as plain LAZ."""

from __future__ import annotations

from pathlib import Path

import laspy
import numpy as np
import pytest

from railseg.errors import OutputError
from railseg.io import las as L
from railseg.io.paths import list_tiles, output_name

COPC = Path(__file__).resolve().parents[1] / "data" / "simple.copc.laz"


def test_copc_reads_as_laz_14():
    tile = L.read_tile(COPC)
    ref = laspy.read(COPC)
    assert len(tile) == len(ref.points) == 1065
    np.testing.assert_allclose(tile.xyz[:, 0], ref.x)
    np.testing.assert_array_equal(tile.classification, ref.classification)


def test_copc_prediction_is_plain_laz_under_the_output_name(tmp_path):
    before = COPC.read_bytes()
    tile = L.read_tile(COPC)
    idx = np.zeros(len(tile), np.uint8)
    dst = tmp_path / output_name(COPC)
    assert dst.name == "simple.laz"
    L.write_prediction(tile, dst, idx)
    assert COPC.read_bytes() == before
    out, ref = laspy.read(dst), laspy.read(COPC)
    assert out.header.are_points_compressed and str(out.header.version) == "1.4"
    assert not [v for v in [*out.header.vlrs, *out.header.evlrs] if v.user_id == "copc"]
    assert out.header.parse_crs() == ref.header.parse_crs()
    np.testing.assert_array_equal(out.X, ref.X)
    np.testing.assert_array_equal(out.gps_time, ref.gps_time)


def test_copc_output_name_is_refused(tmp_path):
    tile = L.read_tile(COPC)
    with pytest.raises(OutputError, match=r"cannot write COPC.*name it out\.laz"):
        L.write_prediction(tile, tmp_path / "out.COPC.laz", np.zeros(len(tile), np.uint8))
    with pytest.raises(OutputError, match="COPC"):
        L.write_points(tmp_path / "p.copc.laz", np.zeros((3, 3)))
    assert list(tmp_path.iterdir()) == []


def test_copc_is_listed_as_a_tile(tmp_path):
    (tmp_path / "a.copc.laz").write_bytes(COPC.read_bytes())
    assert list_tiles(tmp_path).tiles == [tmp_path / "a.copc.laz"]
