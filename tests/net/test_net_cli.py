"""``railseg segment --method net``: the model is checked before any tile is read."""

from __future__ import annotations

import laspy
import numpy as np
from cliruns import run_cli as _run
from lasfiles import make_las
from netmodels import tiny_onnx


def test_net_method_writes_every_point(tmp_path, capsys):
    path, _ = tiny_onnx()
    src, dst = tmp_path / "t.las", tmp_path / "o.las"
    make_las(src, n=400)
    code = _run(["segment", src, dst, "--method", "net", "--model", path, "--threads", "1"])
    assert code == 0, capsys.readouterr().err
    out, inp = laspy.read(dst), laspy.read(src)
    assert len(out.points) == len(inp.points) and (np.asarray(out.X) == np.asarray(inp.X)).all()
    probs = np.column_stack([out[f"prob_{n}"] for n in ("other", "rail", "mast")])
    assert np.isfinite(probs).all()


def test_a_bad_model_is_refused_before_reading(tmp_path, capsys, monkeypatch):
    src = tmp_path / "t.las"
    make_las(src, n=50)
    bad = tmp_path / "model.onnx"
    bad.write_bytes(b"not a model")

    def boom(*a, **k):
        raise AssertionError("a tile was read before the model was checked")

    monkeypatch.setattr("railseg.segment.read_tile", boom)
    for model in (bad, tmp_path / "missing.onnx"):
        assert _run(["segment", src, tmp_path / "o.las", "--method", "net", "--model", model]) == 2
        lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
        assert len(lines) == 1 and str(model) in lines[0]
