"""OnnxSegmenter: checked loading, one-line errors, blocks with overlap, determinism."""

from __future__ import annotations

import numpy as np
import onnx
import pytest
from netmodels import cloud, tiny_onnx

from railseg.classes import NUM_CLASSES
from railseg.errors import InputError
from railseg.net.blocks import block_index
from railseg.net.metadata import META_KEYS
from railseg.net.runtime import OnnxSegmenter


def _rewrite(tmp_path, key: str, value: str):
    m = onnx.load(str(tiny_onnx()[0]))
    for p in m.metadata_props:
        if p.key == META_KEYS[key]:
            p.value = value
    path = tmp_path / f"bad_{key}.onnx"
    onnx.save(m, str(path))
    return path


def test_predict_gives_indices_and_probabilities():
    seg = OnnxSegmenter(tiny_onnx()[0], threads=1, preset="als")
    x = cloud(700, seed=3)
    idx, probs = seg.predict(x, np.full(700, 1000, np.uint16))
    assert idx.dtype == np.uint8 and idx.shape == (700,)
    assert probs.dtype == np.float32 and probs.shape == (700, NUM_CLASSES)
    np.testing.assert_allclose(probs.sum(1), 1.0, atol=1e-5)
    assert (idx == probs.argmax(1)).all()


def test_blocks_cover_every_point_and_overlap():
    x = cloud(4000, seed=4, extent=60.0).astype(np.float64)
    index = block_index(x, 20.0, 2.0)
    blocks = [index[b] for b in range(len(index))]
    seen = np.zeros(len(x), int)
    for b in blocks:
        seen[b] += 1
    assert len(blocks) > 4 and (seen >= 1).all() and (seen > 1).any()
    assert len(block_index(x, 100.0, 2.0)) == 1


def test_blocked_prediction_is_deterministic_across_threads():
    path = tiny_onnx()[0]
    x = cloud(3000, seed=5, extent=40.0)
    one = OnnxSegmenter(path, threads=1)
    one.cfg = one.cfg.model_copy(update={"block_m": 15.0, "overlap_m": 2.0})
    ref = one.predict(x)[1]
    four = OnnxSegmenter(path, threads=4)
    four.cfg = one.cfg
    for _ in range(3):
        assert np.array_equal(four.predict(x)[1], ref)


def test_two_grids_average_shifted_blocks_and_leave_one_block_alone():
    path = tiny_onnx()[0]
    x = cloud(3000, seed=5, extent=40.0)
    seg = OnnxSegmenter(path, threads=1)
    seg.cfg = seg.cfg.model_copy(update={"block_m": 15.0, "overlap_m": 2.0})
    one = seg.predict(x)[1]
    seg.cfg = seg.cfg.model_copy(update={"grids": 2})
    idx, two = seg.predict(x)
    np.testing.assert_allclose(two.sum(1), 1.0, atol=1e-5)
    assert (idx == two.argmax(1)).all() and not np.allclose(one, two)
    assert np.array_equal(seg.predict(x)[1], two)  # deterministic
    small = cloud(500, seed=6, extent=10.0)  # within one block: one run, as with one grid
    assert np.array_equal(seg.predict(small)[1], OnnxSegmenter(path, threads=1).predict(small)[1])


def test_later_grids_run_only_where_the_first_saw_a_railway(monkeypatch):
    from railseg.net import runtime

    seg = OnnxSegmenter(tiny_onnx()[0], threads=1)
    seg.cfg = seg.cfg.model_copy(update={"block_m": 15.0, "overlap_m": 2.0})
    x = cloud(3000, seed=5, extent=40.0)
    one = seg.predict(x)[1]
    seg.cfg = seg.cfg.model_copy(update={"grids": 2})
    monkeypatch.setattr(runtime, "RAILWAY_SEEN", 2.0)  # no point is railway: one grid's run
    assert np.array_equal(seg.predict(x)[1], one)
    monkeypatch.setattr(runtime, "RAILWAY_SEEN", -1.0)  # every point is: both grids in full
    assert not np.allclose(seg.predict(x)[1], one)


def test_not_onnx_is_one_line(tmp_path):
    bad = tmp_path / "model.onnx"
    bad.write_bytes(b"this is not a protobuf at all\n" * 10)
    with pytest.raises(InputError) as e:
        OnnxSegmenter(bad)
    assert "not a loadable ONNX model" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(InputError, match="not found"):
        OnnxSegmenter(tmp_path / "missing.onnx")


@pytest.mark.parametrize(
    ("key", "value", "words"),
    [
        ("features", '["x", "y"]', "features"),
        ("classes", '["other", "rail"]', "classes"),
        ("format", "99", "format"),
    ],
)
def test_metadata_mismatch_names_what_differs(tmp_path, key, value, words):
    with pytest.raises(InputError, match=words) as e:
        OnnxSegmenter(_rewrite(tmp_path, key, value))
    assert "\n" not in str(e.value)


def test_wrong_preset_is_refused():
    with pytest.raises(InputError, match="preset"):
        OnnxSegmenter(tiny_onnx()[0], preset="scan")


def test_zero_points_and_nan_are_input_errors():
    seg = OnnxSegmenter(tiny_onnx()[0], threads=1)
    with pytest.raises(InputError, match="zero points"):
        seg.predict(np.zeros((0, 3), np.float32), source="scan.bin")
    x = cloud(50)
    x[3, 2] = np.nan
    with pytest.raises(InputError, match="non-finite"):
        seg.predict(x)
