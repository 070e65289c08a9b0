"""railseg adapt: a model and its card from a survey's own tiles; bad input is one line and
exit 2 with no model written; the same seed and steps give the same model."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import onnx
import pytest
from onnx import numpy_helper

from railseg.cli import main

ROOT = Path(__file__).resolve().parents[2]


def _fails(argv: list[str], capsys, match: str) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    assert match in err and "Traceback" not in err
    return err


def _weights(path: Path) -> list[np.ndarray]:
    return [numpy_helper.to_array(t) for t in onnx.load(str(path)).graph.initializer]


def test_adapt_writes_a_model_and_its_card_and_repeats_with_the_same_seed(
    tmp_path, small_tile, capsys
):
    tiles = tmp_path / "tiles"
    tiles.mkdir()
    (tiles / "t.laz").write_bytes(small_tile["input"].read_bytes())
    before = (tiles / "t.laz").read_bytes()
    outs = []
    for k in range(2):
        out = tmp_path / f"m{k}.onnx"
        main(["adapt", str(tiles), str(out), "--rounds", "2", "--steps", "2", "--no-progress"])
        outs.append(out)
    err = capsys.readouterr().err
    assert "agreement: rail" in err
    card = json.loads(outs[0].with_suffix(".json").read_text())
    assert card["tiles"] == [str(tiles / "t.laz")] and card["steps"] == [2, 2]
    assert card["rounds"] == 2 and card["anchor_crops"] > 0
    assert set(card["agreement"]) == {"rail", "contact_wire", "catenary_wire", "mast"}
    meta = {p.key: p.value for p in onnx.load(str(outs[0])).metadata_props}
    assert json.loads(meta["card"])["steps"] == [2, 2]
    a, b = _weights(outs[0]), _weights(outs[1])
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert (tiles / "t.laz").read_bytes() == before  # the input is never modified
    # the adapted model is an ALS model railseg runs
    main(["segment", str(tiles / "t.laz"), str(tmp_path / "seg.laz"), "--method", "net",
          "--model", str(outs[0])])  # fmt: skip
    assert (tmp_path / "seg.laz").is_file()


def test_adapt_refuses_bad_input_with_one_line(tmp_path, capsys, no_railway_tile):
    empty = tmp_path / "empty"
    empty.mkdir()
    out = tmp_path / "m.onnx"
    _fails(["adapt", str(empty), str(out)], capsys, "holds no LAS/LAZ tiles")
    _fails(["adapt", str(no_railway_tile), str(out), "--steps", "1"], capsys, "finds no railway")
    scan = ROOT / "railseg" / "models" / "scan.onnx"
    _fails(["adapt", str(no_railway_tile), str(out), "--base", str(scan)], capsys, "not an ALS")
    _fails(["adapt", str(no_railway_tile), str(tmp_path / "no" / "m.onnx")], capsys, "not exist")
    _fails(["adapt", str(no_railway_tile), str(no_railway_tile)], capsys, "refusing to write")
    _fails(["adapt", str(no_railway_tile), str(out), "--teacher", "x"], capsys, "unknown --teacher")
    assert not out.exists() and not out.with_suffix(".json").exists()


@pytest.mark.skipif(os.name != "posix", reason="signals")
def test_ctrl_c_leaves_no_model(tmp_path, small_tile):
    out = tmp_path / "m.onnx"
    cmd = [sys.executable, "-m", "railseg", "adapt", str(small_tile["input"]), str(out),
           "--steps", "100000", "--no-progress"]  # fmt: skip
    proc = subprocess.Popen(
        cmd, cwd=ROOT, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint
    )
    time.sleep(12)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert not out.exists() and not list(tmp_path.glob("*.onnx*"))


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)
