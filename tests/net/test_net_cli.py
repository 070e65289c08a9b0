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


def test_a_file_without_intensities_is_labelled_with_a_warning(tmp_path, capsys):
    path, _ = tiny_onnx()
    src, dst = tmp_path / "t.las", tmp_path / "o.las"
    las = make_las(src, n=300)
    las.intensity = np.zeros(300, np.uint16)
    las.write(src)
    code = _run(["segment", src, dst, "--method", "net", "--model", path, "--threads", "1"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "has no intensities" in captured.out + captured.err
    assert len(laspy.read(dst).points) == 300
    make_las(src, n=300)  # with intensities: no such warning
    assert _run(["segment", src, tmp_path / "o2.las", "--method", "net", "--model", path]) == 0
    captured = capsys.readouterr()
    assert "has no intensities" not in captured.out + captured.err


def test_a_bad_model_is_refused_before_reading(tmp_path, capsys, monkeypatch):
    src = tmp_path / "t.las"
    make_las(src, n=50)
    bad = tmp_path / "model.onnx"
    bad.write_bytes(b"not a model")

    def boom(*a, **k):
        raise AssertionError("a tile was read before the model was checked")

    monkeypatch.setattr("railseg.segment_tile.read_tile", boom)
    for model in (bad, tmp_path / "missing.onnx"):
        assert _run(["segment", src, tmp_path / "o.las", "--method", "net", "--model", model]) == 2
        lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
        assert len(lines) == 1 and str(model) in lines[0]


def _infer_module():
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("infer_script", root / "infer.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_infer_py_runs_auto_unless_told_otherwise(tmp_path, capsys):
    infer = _infer_module()
    assert infer.segment_args(["a", "b"]) == ["segment", "--method", "auto", "a", "b"]
    assert infer.segment_args(["a", "b", "--method", "classical"])[1:4] == ["a", "b", "--method"]
    assert infer.segment_args(["--method=classical", "a", "b"]) == [
        "segment", "--method=classical", "a", "b"]  # fmt: skip
    path, _ = tiny_onnx()
    src, dst = tmp_path / "t.las", tmp_path / "o.las"
    make_las(src, n=300)
    args = infer.segment_args([str(src), str(dst), "--model", str(path), "--threads", "1"])
    assert _run(args) == 0, capsys.readouterr().err
    assert "prob_rail" in laspy.read(dst).point_format.dimension_names
