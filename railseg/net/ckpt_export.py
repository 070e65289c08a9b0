"""``railseg export``: a ``train.py`` checkpoint to a checked ONNX file."""

from __future__ import annotations

from pathlib import Path

from railseg.io.atomic_dir import check_outside
from railseg.net.export import example_inputs, export_onnx
from railseg.net.module import model_from_checkpoint
from railseg.net.runtime import OnnxSegmenter


def export_checkpoint(checkpoint: Path | str, out: Path | str) -> str:
    """``railseg export``: the network of a ``train.py`` checkpoint written to ``out`` as ONNX,
    then loaded back and checked (:class:`~railseg.net.runtime.OnnxSegmenter`: metadata and a
    probe block); returns the model's preset. ``out`` may not be the checkpoint (checked
    before anything is read)."""
    checkpoint, out = Path(checkpoint), Path(out)
    check_outside(out, [checkpoint], "ONNX file")
    model = model_from_checkpoint(checkpoint)
    export_onnx(model, out, example_inputs(model.cfg), {"checkpoint": checkpoint.name})
    OnnxSegmenter(out, threads=1)  # reads back and checks what was written
    return model.cfg.preset
