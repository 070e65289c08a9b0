"""railseg.io.las: round trips, preservation, classification rule and bad input."""

from __future__ import annotations

import os

import laspy
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lasfiles import RD, UTM, make_las

from railseg import classes
from railseg.errors import InputError, OutputError
from railseg.io import las as L

FORMATS = [1, 3, 6, 7, 8]


@pytest.mark.parametrize("suffix", [".las", ".laz"])
@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("origin", [RD, UTM], ids=["RD", "UTM"])
def test_round_trip(tmp_path, suffix, fmt, origin):
    src = tmp_path / f"in{suffix}"
    ref = make_las(src, point_format=fmt, origin=origin, extra=True)
    before = src.read_bytes()
    n = len(ref.points)
    idx = np.zeros(n, dtype=np.uint8)
    dst = tmp_path / f"out{suffix}"
    L.write_prediction(L.read_tile(src), dst, idx)
    assert src.read_bytes() == before, "input must never be modified"
    out = laspy.read(dst)
    assert str(out.header.version) == "1.4"
    assert out.point_format.id == L.OUTPUT_FORMAT[fmt]
    assert out.header.are_points_compressed == (suffix == ".laz")
    assert len(out.points) == n
    # coordinates within the scale (1 mm), same order
    for a in "xyz":
        assert np.max(np.abs(np.asarray(out[a]) - np.asarray(ref[a]))) <= 0.0005 + 1e-9
    np.testing.assert_array_equal(out.intensity, ref.intensity)
    np.testing.assert_array_equal(out.reflectance, ref.reflectance)
    np.testing.assert_array_equal(out.tag, ref.tag)
    if fmt in (1, 3, 6, 7, 8):
        np.testing.assert_array_equal(out.gps_time, ref.gps_time)
    if fmt in (3, 7, 8):
        np.testing.assert_array_equal(out.red, ref.red)
    # "other" keeps its code except stale railway codes, which become 1
    expect = np.where(np.isin(ref.classification, classes.RAILWAY_CODES), 1, ref.classification)
    np.testing.assert_array_equal(out.classification, expect)
    lookup = [v for v in out.header.vlrs if type(v).__name__ == "ClassificationLookupVlr"]
    assert lookup and lookup[0][10] == "rail"


def test_crs_is_preserved(las_factory, tmp_path):
    src, _ = las_factory(point_format=6, crs=True)
    dst = tmp_path / "out.las"
    L.write_prediction(src, dst, np.zeros(500, dtype=np.uint8))
    crs_in = laspy.read(src).header.parse_crs()
    crs_out = laspy.read(dst).header.parse_crs()
    assert crs_out is not None and crs_out == crs_in


def test_prediction_codes_and_probabilities(las_factory, tmp_path):
    src, ref = las_factory(point_format=7, n=400)
    rng = np.random.default_rng(1)
    idx = rng.integers(0, classes.NUM_CLASSES, 400).astype(np.uint8)
    probs = rng.dirichlet(np.ones(classes.NUM_CLASSES), 400)
    dst = tmp_path / "pred.laz"
    L.write_prediction(L.read_tile(src), dst, idx, probs)
    out = laspy.read(dst)
    for c in classes.CLASSES[1:]:
        assert np.all(out.classification[idx == c.index] == c.las_code)
    other = idx == classes.OTHER
    orig = ref.classification[other]
    np.testing.assert_array_equal(
        out.classification[other], np.where(np.isin(orig, classes.RAILWAY_CODES), 1, orig)
    )
    np.testing.assert_allclose(out.prob_rail, probs[:, 1].astype(np.float32))
    ent = -(probs * np.log(probs)).sum(1)
    np.testing.assert_allclose(out.entropy, ent, rtol=1e-5)
    # running again on our own output replaces, not duplicates, the prediction dims
    dst2 = tmp_path / "pred2.laz"
    L.write_prediction(L.read_tile(dst), dst2, idx, probs)
    names = list(laspy.read(dst2).point_format.extra_dimension_names)
    assert names.count("prob_rail") == 1


def test_chunked_equals_whole(las_factory, tmp_path):
    src, ref = las_factory(n=1234, point_format=3)
    tile = L.read_tile(src, chunk_size=100)
    np.testing.assert_allclose(tile.xyz[:, 0], ref.x)
    np.testing.assert_array_equal(tile.classification, ref.classification)
    assert np.all(tile.origin <= tile.xyz.min(axis=0))
    local = tile.local_xyz()
    assert local.dtype == np.float32 and np.abs(local).max() < 1e3
    dst = tmp_path / "o.las"
    L.write_prediction(src, dst, np.zeros(1234, np.uint8), chunk_size=100)
    assert len(laspy.read(dst).points) == 1234


def test_write_points_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    xyz = UTM + rng.uniform(0, 100, (300, 3))
    cls = rng.integers(0, 20, 300).astype(np.uint8)
    inst = rng.integers(0, 9, 300).astype(np.uint32)
    path = tmp_path / "w.laz"
    L.write_points(
        path, xyz, classification=cls, extra={"instance": inst}, scan_angle=np.zeros(300)
    )
    tile = L.read_tile(path)
    assert np.max(np.abs(tile.xyz - xyz)) <= 0.0005 + 1e-9
    np.testing.assert_array_equal(tile.classification, cls)
    np.testing.assert_array_equal(laspy.read(path).instance, inst)


def test_output_refuses_input_path(las_factory):
    src, _ = las_factory()
    before = src.read_bytes()
    with pytest.raises(OutputError, match="input"):
        L.write_prediction(L.read_tile(src), src, np.zeros(500, np.uint8))
    with pytest.raises(OutputError, match="input"):
        L.write_prediction(src, src, np.zeros(500, np.uint8))
    assert src.read_bytes() == before


def test_failed_write_leaves_nothing(las_factory, tmp_path):
    src, _ = las_factory()
    dst = tmp_path / "out.las"
    with pytest.raises(ValueError):
        L.write_prediction(src, dst, np.zeros(10, np.uint8))  # wrong length
    assert not dst.exists()
    assert not [p for p in tmp_path.iterdir() if p.suffix == ".tmp"]


def _truncate(path, keep):
    data = path.read_bytes()
    path.write_bytes(data[:keep])


@pytest.mark.parametrize(
    "case, match",
    [
        ("missing", "no such file"),
        ("directory", "not a file"),
        ("text", "not a LAS"),
        ("truncated_las", "truncated"),
        ("truncated_laz", "truncated|not a readable"),
        ("empty", "zero points"),
        ("nan_scale", "NaN"),
        ("count_mismatch", "holds 200 records"),
        ("bounds_mismatch", "bounds"),
    ],
)
def test_bad_input(tmp_path, case, match):
    path = tmp_path / ("t.laz" if case == "truncated_laz" else "t.las")
    if case == "missing":
        pass
    elif case == "directory":
        path.mkdir()
    elif case == "text":
        path.write_text("x,y,z\n1,2,3\n" * 50)
    elif case == "truncated_las":
        make_las(path, n=1000)
        _truncate(path, path.stat().st_size - 700)
    elif case == "truncated_laz":
        make_las(path, n=3000)
        _truncate(path, path.stat().st_size // 2)
    elif case == "empty":
        make_las(path, n=0)
    elif case in ("nan_scale", "count_mismatch", "bounds_mismatch"):
        make_las(path, n=200)
        raw = bytearray(path.read_bytes())
        if case == "nan_scale":
            raw[131:139] = np.float64(np.nan).tobytes()  # x scale factor
        elif case == "count_mismatch":
            raw[247:255] = np.uint64(150).tobytes()  # LAS 1.4 point count < records
            raw[107:111] = np.uint32(150).tobytes()
        else:
            raw[179:187] = np.float64(85001.0).tobytes()  # max x lies below the data
        path.write_bytes(bytes(raw))
    with pytest.raises(InputError, match=match) as info:
        L.read_tile(path)
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_nan_coordinates_refused_on_write(tmp_path):
    xyz = np.array([[1.0, 2.0, np.nan], [0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="NaN"):
        L.write_points(tmp_path / "n.las", xyz)
    assert not (tmp_path / "n.las").exists()


@pytest.fixture(scope="module")
def good_bytes(tmp_path_factory):
    out = {}
    for suffix in (".las", ".laz"):
        p = tmp_path_factory.mktemp("g") / f"good{suffix}"
        ref = make_las(p, n=300, point_format=3, extra=True)
        out[suffix] = (p.read_bytes(), ref)
    return out


@settings(
    max_examples=int(os.environ.get("RAILSEG_FUZZ_EXAMPLES", "60")),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    suffix=st.sampled_from([".las", ".laz"]),
    edits=st.lists(
        st.tuples(st.one_of(st.integers(0, 400), st.integers(0, 20000)), st.integers(0, 255)),
        min_size=1,
        max_size=8,
    ),
    cut=st.one_of(st.none(), st.integers(0, 20000)),
)
def test_random_corruption_reads_cleanly_or_errors(good_bytes, tmp_path, suffix, edits, cut):
    """Random byte corruption gives a clean InputError or a read that passes all checks."""
    data, ref = good_bytes[suffix]
    raw = bytearray(data)
    for pos, val in edits:
        raw[pos % len(raw)] = val
    if cut is not None:
        raw = raw[: cut % len(raw)]
    path = tmp_path / f"c{suffix}"
    path.write_bytes(bytes(raw))
    try:
        tile = L.read_tile(path)
    except InputError as exc:
        assert str(path) in str(exc) and "\n" not in str(exc)
        return
    header = tile.header
    assert len(tile) == header.point_count > 0
    assert np.all(np.isfinite(tile.xyz))
    tol = 2 * np.asarray(header.scales) + 1e-3
    assert np.all(tile.xyz.min(0) >= np.asarray(header.mins) - tol)
    assert np.all(tile.xyz.max(0) <= np.asarray(header.maxs) + tol)


def test_prediction_refuses_header_that_disagrees(tmp_path):
    src = tmp_path / "b.las"
    make_las(src, n=200)
    raw = bytearray(src.read_bytes())
    raw[179:187] = np.float64(85001.0).tobytes()  # max x lies below the data
    src.write_bytes(bytes(raw))
    dst = tmp_path / "o.las"
    with pytest.raises(InputError, match="bounds"):
        L.write_prediction(src, dst, np.zeros(200, np.uint8))
    assert not dst.exists()


def test_garbage_after_signature_fails_fast(tmp_path):
    """LASF followed by random bytes once made the parser loop on a huge VLR count."""
    path = tmp_path / "g.las"
    path.write_bytes(b"LASF" + np.random.default_rng(0).bytes(4000))
    with pytest.raises(InputError):
        L.read_tile(path)


@pytest.mark.parametrize("suffix", [".las", ".laz"])
def test_prediction_from_kept_records_matches_rereading(tmp_path, suffix):
    src = tmp_path / f"k{suffix}"
    make_las(src, n=2500, point_format=1, extra=True)
    tile = L.read_tile(src, chunk_size=700, keep_records=True)
    assert [len(r) for r in tile.records] == [700, 700, 700, 400]
    idx = np.random.default_rng(0).integers(0, 5, 2500).astype(np.uint8)
    L.write_prediction(src, tmp_path / f"a{suffix}", idx)
    L.write_prediction(src, tmp_path / f"b{suffix}", idx, records=tile.records)
    a, b = laspy.read(tmp_path / f"a{suffix}"), laspy.read(tmp_path / f"b{suffix}")
    assert a.points.array.tobytes() == b.points.array.tobytes()
    with pytest.raises(ValueError, match="records"):
        L.write_prediction(src, tmp_path / f"c{suffix}", idx, records=tile.records[:2])


def test_iter_chunks_checks_count_and_bounds(tmp_path):
    src = tmp_path / "c.las"
    ref = make_las(src, n=1000)
    chunks = list(L.iter_chunks(src, chunk_size=300))
    assert [len(c) for c in chunks] == [300, 300, 300, 100]
    np.testing.assert_allclose(np.concatenate([c.x for c in chunks]), ref.x)
    raw = bytearray(src.read_bytes())
    raw[179:187] = np.float64(85001.0).tobytes()  # max x below the data
    src.write_bytes(bytes(raw))
    with pytest.raises(InputError, match="bounds"):
        list(L.iter_chunks(src))


def test_laz_without_backend_is_a_clean_error(tmp_path, monkeypatch):
    path = tmp_path / "t.laz"
    make_las(path, n=100)
    monkeypatch.setattr(laspy.LazBackend, "detect_available", staticmethod(lambda: ()))
    with pytest.raises(InputError, match="no LAZ backend"):
        L.read_tile(path)
