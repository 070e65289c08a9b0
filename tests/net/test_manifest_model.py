"""A directory run's manifest knows the model: another model at the same path reruns every
tile; the buffer, which only the classical method reads, reruns classical tiles only."""

from __future__ import annotations

import shutil

import numpy as np
from cliruns import run_cli as _run
from lasfiles import make_las
from netmodels import TINY, cloud

from railseg.net.config import NetConfig


def _export(path, seed: int):
    """A tiny exported network of its own weights (``seed``)."""
    import torch

    from railseg.net.export import export_onnx
    from railseg.net.inputs import point_features
    from railseg.net.model import build_model, model_tables

    torch.set_num_threads(1)
    cfg = NetConfig.model_validate({**TINY.model_dump(), "seed": seed})
    torch.manual_seed(seed)
    model = build_model(cfg).eval()
    x = cloud(300, seed=2)
    export_onnx(model, path, {"feats": point_features(x), **model_tables(cfg, x)})
    return path


def _probs(path) -> np.ndarray:
    import laspy

    las = laspy.read(path)
    return np.column_stack([np.asarray(las[f"prob_{n}"]) for n in ("other", "rail", "mast")])


def _written(err: str) -> str:
    line = next(ln for ln in err.splitlines() if "written" in ln and "of" in ln)
    return " ".join(line.replace("│", " ").split())


def test_another_model_at_the_same_path_reruns_every_tile(tmp_path, capsys):
    a, b = _export(tmp_path / "a.onnx", 3), _export(tmp_path / "b.onnx", 4)
    assert a.read_bytes() != b.read_bytes()
    tiles, out, fresh = tmp_path / "tiles", tmp_path / "out", tmp_path / "fresh"
    tiles.mkdir()
    for k in range(2):
        make_las(tiles / f"t{k}.las", n=300, seed=k)
    model = tmp_path / "model.onnx"
    shutil.copy(a, model)
    args = ["--method", "net", "--model", model, "--threads", "1", "--no-progress"]
    assert _run(["segment", tiles, out, *args]) == 0
    first = _probs(out / "t0.las")
    capsys.readouterr()
    assert _run(["segment", tiles, out, *args]) == 0  # the same model: up to date
    assert "written 0 of 2" in _written(capsys.readouterr().err)
    shutil.copy(b, model)  # another model under the same name
    assert _run(["segment", tiles, out, *args]) == 0
    assert "written 2 of 2" in _written(capsys.readouterr().err)
    assert _run(["segment", tiles, fresh, "--method", "net", "--model", b, "--threads", "1"]) == 0
    for k in range(2):
        assert (_probs(out / f"t{k}.las") == _probs(fresh / f"t{k}.las")).all()
    assert not (first == _probs(out / "t0.las")).all()


def test_the_buffer_reruns_classical_tiles_but_not_network_ones(tmp_path, capsys):
    a = _export(tmp_path / "a.onnx", 3)
    tiles = tmp_path / "tiles"
    tiles.mkdir()
    for k in range(2):
        make_las(tiles / f"t{k}.las", n=300, seed=k)
    runs = {
        "net": ["--method", "net", "--model", a, "--threads", "1"],
        "classical": ["--method", "classical"],
    }
    for name, args in runs.items():
        out = tmp_path / name
        assert _run(["segment", tiles, out, *args, "--no-progress", "--buffer", "20"]) == 0
        capsys.readouterr()
        assert _run(["segment", tiles, out, *args, "--no-progress", "--buffer", "5"]) == 0
        want = "written 0 of 2" if name == "net" else "written 2 of 2"
        assert want in _written(capsys.readouterr().err), name
