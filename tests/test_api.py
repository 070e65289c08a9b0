"""The Python API (docs/api.md): the same outputs as the command line, one exception type."""

from __future__ import annotations

import hashlib
import pydoc

import laspy
import numpy as np
import pytest
from cliruns import run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

import railseg
from railseg.errors import InputError, OutputError, RailsegError


def _sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("method", ["classical", "auto"])
def test_segment_writes_what_the_command_writes(small_tile, tmp_path, method):
    src = small_tile["input"]
    cli = tmp_path / "cli.laz"
    assert run_cli(["segment", src, cli, "--method", method]) == 0
    seg = railseg.segment(src, method=method)
    assert seg.write(tmp_path / "api.laz") == tmp_path / "api.laz"
    assert _sha(tmp_path / "api.laz") == _sha(cli)
    las = laspy.read(cli)
    assert np.array_equal(np.asarray(las.classification), seg.las_codes)
    assert np.array_equal(np.asarray(las.entropy), seg.entropy)
    assert np.array_equal(np.asarray(las.prob_rail), seg.probs[:, 1])
    # a LasData read by the user gives the same file; it is not modified
    data = laspy.read(src)
    before = data.points.array.copy()
    railseg.segment(data, method=method).write(tmp_path / "las.laz")
    assert _sha(tmp_path / "las.laz") == _sha(cli)
    assert np.array_equal(data.points.array, before)


def test_segment_finds_the_tracks_and_their_gauge(small_tile):
    seg = railseg.segment(small_tile["input"], method="classical")
    assert len(seg) == len(seg.classes) == len(seg.probs) == len(seg.entropy)
    assert seg.classes.dtype == np.uint8 and seg.probs.shape[1] == 5
    assert len(seg.tracks) == 2
    rail = cKDTree(seg.xyz[seg.classes == 1][:, :2])
    for t in seg.tracks:
        assert 1.40 < t.gauge < 1.47 and t.length > 40
        for line in (t.left, t.right):  # projected coordinates, on the tile's rail points
            assert np.median(rail.query(line[:, :2])[0]) < 0.2


def test_segment_of_arrays_matches_the_file(small_tile):
    src = small_tile["input"]
    las = laspy.read(src)
    xyz = np.column_stack([las.x, las.y, las.z])
    cols = [las.intensity, las.return_number, las.number_of_returns]
    from_file = railseg.segment(src, method="classical")
    from_array = railseg.segment(np.column_stack([xyz, *cols]), method="classical")
    from_dict = railseg.segment(
        {"xyz": xyz, "intensity": cols[0], "classification": las.classification},
        method="classical",
    )
    assert np.array_equal(from_array.classes, from_file.classes)
    assert np.array_equal(from_dict.classes, from_file.classes)
    assert np.array_equal(from_dict.las_codes, from_file.las_codes)


def test_segment_takes_neighbours_as_the_command_does_for_a_folder(tmp_path):
    from tiledata import CLEAN, PLAIN

    from synthetic.als import generate_tiles

    generate_tiles(tmp_path / "als", tiles=2, seed=3, size=60, n_tracks=1, progress=False,
                   scene_overrides=PLAIN, **CLEAN)  # fmt: skip
    inputs = sorted((tmp_path / "als").glob("*_input.laz"))
    folder = tmp_path / "in"
    folder.mkdir()
    for p in inputs:
        (folder / p.name).write_bytes(p.read_bytes())
    tiles = sorted(folder.glob("*.laz"))
    assert run_cli(["segment", folder, tmp_path / "cli", "--method", "classical"]) == 0
    for t in tiles:
        others = [o for o in tiles if o != t]
        railseg.segment(t, method="classical", neighbours=others).write(tmp_path / t.name)
        assert _sha(tmp_path / t.name) == _sha(tmp_path / "cli" / t.name)


def test_a_tile_with_no_railway(no_railway_tile, tmp_path):
    seg = railseg.segment(no_railway_tile, method="classical")
    assert not seg.found_railway and seg.tracks == [] and len(seg) > 0
    out = seg.write(tmp_path / "out.laz")
    assert laspy.read(out).header.point_count == len(seg)


@pytest.mark.parametrize(
    ("data", "kwargs", "says"),
    [
        (np.zeros((5, 2)), {}, "(N, 3) to (N, 6)"),
        (np.array([[0.0, 0.0, np.nan]] * 3), {}, "NaN or infinite"),
        ({"xy": np.zeros((3, 2))}, {}, "unknown field"),
        ({"xyz": np.zeros((3, 3)), "intensity": [1, 2]}, {}, "one value per point"),
        (np.column_stack([np.zeros((3, 3)), [-1, 0, 1]]), {}, "whole numbers in 0-65535"),
        ("missing.laz", {}, "missing.laz"),
        (object(), {}, "cannot segment"),
        (np.zeros((3, 3)), {"method": "deep"}, "unknown method"),
        (np.zeros((3, 3)), {"config": {"nope": 1}}, "config error at nope"),
        (np.zeros((3, 3)), {"method": "net", "model": "no.onnx"}, "no.onnx"),
    ],
)
def test_bad_input_is_one_railseg_error(tmp_path, monkeypatch, data, kwargs, says):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RailsegError) as exc:
        railseg.segment(data, **kwargs)
    assert isinstance(exc.value, InputError)
    text = str(exc.value)
    assert says in text and "\n" not in text


def test_a_corrupt_file_is_the_command_lines_line(tmp_path, capsys):
    bad = tmp_path / "bad.laz"
    bad.write_bytes(b"LASF" + b"\0" * 300)
    with pytest.raises(InputError) as exc:
        railseg.segment(bad, method="classical")
    assert run_cli(["segment", bad, tmp_path / "out", "--method", "classical"]) == 2
    assert str(exc.value) in capsys.readouterr().err.replace("\n", " ")


def test_write_refuses_the_input_and_a_missing_folder(small_tile, tmp_path):
    seg = railseg.segment(small_tile["input"], method="classical")
    with pytest.raises(OutputError):
        seg.write(small_tile["input"])
    with pytest.raises(OutputError, match="does not exist"):
        seg.write(tmp_path / "nowhere" / "x.laz")


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(0, 300),
    bad=st.sampled_from([None, np.nan, np.inf, -np.inf]),
    seed=st.integers(0, 2**16),
)
def test_any_array_gives_a_result_or_one_error(n, bad, seed):
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(-50, 50, (n, 3)) + [500_000.0, 5_500_000.0, 100.0]
    if bad is not None and n:
        xyz[rng.integers(n), rng.integers(3)] = bad
    try:
        seg = railseg.segment(xyz, method="classical")
    except InputError as exc:
        assert bad is not None and "\n" not in str(exc)
        return
    assert bad is None or n == 0
    assert len(seg) == n and seg.probs.shape == (n, 5)
    assert np.allclose(seg.xyz, xyz, atol=6e-4)  # held at 1 mm, in input order


def test_the_public_names_resolve_and_help_shows_an_example():
    """(Hints and examples of every name: tests/test_type_hints.py.)"""
    assert sorted(railseg.__all__) == sorted([*railseg._EXPORTS, "__version__"])
    assert "Example" in pydoc.render_doc(railseg.segment)
    assert set(railseg._EXPORTS) <= set(dir(railseg))
    with pytest.raises(AttributeError):
        railseg.no_such_name  # noqa: B018
