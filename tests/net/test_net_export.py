"""ONNX export: torch and onnxruntime agree, outputs identical at 1, 2 and 4 threads."""

from __future__ import annotations

import json

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch
from netmodels import TINY, cloud, tiny_onnx

from railseg.classes import NAMES
from railseg.net.inputs import FEATURES, point_features
from railseg.net.metadata import META_KEYS, graph_inputs
from railseg.net.model import model_tables


def _feeds(n: int, seed: int) -> dict[str, np.ndarray]:
    x = cloud(n, seed=seed, extent=20.0)
    return {"feats": point_features(x), **model_tables(TINY, x)}


def _session(threads: int) -> ort.InferenceSession:
    opts = ort.SessionOptions()
    opts.intra_op_num_threads, opts.inter_op_num_threads = threads, 1
    opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    return ort.InferenceSession(str(tiny_onnx()[0]), opts, providers=["CPUExecutionProvider"])


def test_torch_and_onnxruntime_agree_on_other_sizes():
    path, net = tiny_onnx()
    sess = _session(1)
    torch.set_num_threads(1)
    for n, seed in ((50, 5), (1500, 6)):  # other point and voxel counts than the export's
        feeds = _feeds(n, seed)
        got = sess.run(["logits"], feeds)[0]
        with torch.no_grad():
            tabs = {k: torch.from_numpy(v) for k, v in feeds.items() if k != "feats"}
            want = net(torch.from_numpy(feeds["feats"]), **tabs).numpy()
        assert got.shape == (n, len(NAMES))
        np.testing.assert_allclose(got, want, atol=1e-4, rtol=0)


def test_identical_outputs_over_runs_and_thread_counts():
    feeds = _feeds(3000, 7)
    ref = None
    for threads in (1, 2, 4):
        sess = _session(threads)
        for _ in range(10):
            out = sess.run(["logits"], feeds)[0]
            ref = out if ref is None else ref
            assert np.array_equal(out, ref), threads


def test_export_refuses_examples_that_would_fix_an_axis(tmp_path):
    from railseg.net.export import example_inputs, export_onnx
    from railseg.net.model import build_model

    feeds = example_inputs(TINY, n=1)
    with pytest.raises(ValueError, match=">= 2"):
        export_onnx(build_model(TINY), tmp_path / "m.onnx", feeds)
    assert not list(tmp_path.iterdir())


def test_metadata_and_named_dynamic_inputs():
    m = onnx.load(str(tiny_onnx()[0]))
    meta = {p.key: p.value for p in m.metadata_props}
    assert json.loads(meta[META_KEYS["features"]]) == list(FEATURES)
    assert json.loads(meta[META_KEYS["classes"]]) == list(NAMES)
    assert json.loads(meta[META_KEYS["voxels"]]) == list(TINY.voxel_sizes)
    assert meta[META_KEYS["preset"]] == "als" and meta[META_KEYS["format"]] == "1"
    assert json.loads(meta[META_KEYS["config"]]) == json.loads(TINY.model_dump_json())
    assert [i.name for i in m.graph.input] == graph_inputs(TINY)
    assert [o.name for o in m.graph.output] == ["logits"]
    assert m.opset_import[0].version == 18
    point_axis = m.graph.input[0].type.tensor_type.shape.dim[0]
    assert point_axis.dim_param and not point_axis.dim_value
    ops = {n.op_type for n in m.graph.node}
    assert not {o for o in ops if "Scatter" in o}, ops
