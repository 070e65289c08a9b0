"""``railseg export``: a ``train.py`` checkpoint to a checked ONNX file."""

from __future__ import annotations

from pathlib import Path

from railseg.errors import InputError
from railseg.io.atomic import atomic_path
from railseg.io.atomic_dir import check_outside
from railseg.net.export import example_inputs, export_onnx
from railseg.net.model import PointVoxelNet
from railseg.net.module import model_from_checkpoint
from railseg.net.runtime import OnnxSegmenter


def export_checkpoint(checkpoint: Path | str, out: Path | str) -> str:
    """``railseg export``: the network of a ``train.py`` checkpoint written to ``out`` as ONNX,
    loaded back and checked (:class:`~railseg.net.runtime.OnnxSegmenter`: metadata and a
    probe block) before it replaces ``out``; returns the model's preset. ``out`` may not be
    the checkpoint (checked before anything is read)."""
    checkpoint, out = Path(checkpoint), Path(out)
    check_outside(out, [checkpoint], "ONNX file")
    model = model_from_checkpoint(checkpoint)
    write_checked(model, out, {"checkpoint": checkpoint.name})
    return model.cfg.preset


def write_checked(model: PointVoxelNet, out: Path, metadata: dict[str, str]) -> None:
    """``model`` written to ``out`` as ONNX with ``metadata``, loaded back and checked
    (:class:`~railseg.net.runtime.OnnxSegmenter`) before it replaces ``out``: a file that
    fails the check never does."""
    with atomic_path(out) as tmp:
        export_onnx(model, tmp, example_inputs(model.cfg), metadata)
        try:
            OnnxSegmenter(tmp, threads=1)
        except InputError as exc:
            raise InputError(out, exc.problem) from None
