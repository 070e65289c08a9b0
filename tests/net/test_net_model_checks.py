"""Every model is checked before use: scores one per class and finite on a probe block, at
load; non-finite scores on the input are an error too; sparse blocks run packed with the
same probabilities as block by block."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
import pytest
from netmodels import cloud, tiny_onnx
from onnx import helper, numpy_helper

from railseg.cli import main
from railseg.errors import InputError
from railseg.net import runtime
from railseg.net.runtime import OnnxSegmenter


def _edited(tmp_path: Path, name: str, how: str) -> Path:
    """The tiny model with its ``logits`` output passed through one more node."""
    m = onnx.load(str(tiny_onnx()[0]))
    g = m.graph
    old = g.output[0].name
    for node in g.node:
        node.output[:] = [f"{old}_raw" if o == old else o for o in node.output]
    if how == "nan":
        g.initializer.append(numpy_helper.from_array(np.array(np.nan, np.float32), "nan_k"))
        g.node.append(helper.make_node("Mul", [f"{old}_raw", "nan_k"], [old]))
    else:  # three scores a point instead of five
        for n, v in (("s0", [0]), ("s1", [3]), ("ax", [1])):
            g.initializer.append(numpy_helper.from_array(np.array(v, np.int64), n))
        g.node.append(helper.make_node("Slice", [f"{old}_raw", "s0", "s1", "ax"], [old]))
    del g.output[0].type.tensor_type.shape.dim[:]
    path = tmp_path / f"{name}.onnx"
    onnx.save(m, str(path))
    return path


def test_a_model_of_three_classes_is_refused_at_load(tmp_path):
    with pytest.raises(InputError, match=r"3 scores per point; railseg has 5 classes"):
        OnnxSegmenter(_edited(tmp_path, "three", "slice"), threads=1)


def test_a_model_giving_nan_is_refused_at_load(tmp_path):
    with pytest.raises(InputError, match="non-finite scores"):
        OnnxSegmenter(_edited(tmp_path, "nan", "nan"), threads=1)


def test_segment_with_a_bad_model_is_one_line_and_exit_2(tmp_path, capsys):
    from tiledata import write_no_railway

    tile = write_no_railway(tmp_path / "in.laz")
    for how in ("nan", "slice"):
        model = _edited(tmp_path, how, how)
        with pytest.raises(SystemExit) as exc:
            main(["segment", str(tile), str(tmp_path / f"out_{how}") + "/", "--method", "net",
                  "--model", str(model)])  # fmt: skip
        err = capsys.readouterr().err
        assert exc.value.code == 2 and "Traceback" not in err
        assert str(model) in err and len(err.strip().splitlines()) == 1
        assert not any((tmp_path / f"out_{how}").glob("*.la[sz]"))


def test_sparse_blocks_run_packed_with_the_probabilities_of_single_blocks(monkeypatch):
    seg = OnnxSegmenter(tiny_onnx()[0], threads=1)
    rng = np.random.default_rng(5)
    parts = [cloud(60, seed=s, extent=8.0) + [k * 300.0, 0.0, 0.0] for k, s in enumerate(range(9))]
    x = np.concatenate(parts).astype(np.float64)[rng.permutation(540)]
    inten = rng.integers(100, 5000, len(x)).astype(np.uint16)
    idx, probs = seg.predict(x, inten)
    assert seg.skipped == 0
    monkeypatch.setattr(runtime, "PACK_BELOW", 0)  # every block on its own
    idx1, probs1 = seg.predict(x, inten)
    np.testing.assert_allclose(probs, probs1, atol=2e-5)
    assert (idx == idx1).mean() > 0.99


def test_export_never_writes_over_its_checkpoint(tmp_path, capsys):
    ckpt = tmp_path / "last.ckpt"
    ckpt.write_bytes(b"weights")
    (tmp_path / "link.onnx").symlink_to(ckpt)
    for out in (ckpt, tmp_path / "." / "last.ckpt", tmp_path / "link.onnx"):
        with pytest.raises(SystemExit) as exc:
            main(["export", str(ckpt), str(out)])
        err = capsys.readouterr().err
        assert exc.value.code == 2 and "refusing to write over an input" in err
        assert ckpt.read_bytes() == b"weights"


def test_blocks_too_sparse_for_a_railway_are_labelled_other_and_counted():
    seg = OnnxSegmenter(tiny_onnx()[0], threads=1)
    dense = cloud(400, seed=1, extent=10.0).astype(np.float64)
    lone = np.array([[500.0, 0.0, 1.0], [500.0, 900.0, 2.0], [-700.0, 300.0, 0.5]])
    x = np.concatenate([dense, lone])
    idx, probs = seg.predict(x)
    assert seg.skipped == 3
    assert (idx[-3:] == 0).all() and np.array_equal(
        probs[-3:], np.eye(5, dtype=np.float32)[[0] * 3]
    )
    _, alone = seg.predict(dense)  # the dense block is run as if the lone points were absent
    np.testing.assert_allclose(probs[:400], alone, atol=2e-5)
