"""Export a :class:`~railseg.net.model.PointVoxelNet` to ONNX with the metadata the runtime checks.

``export_onnx(model, path, example_inputs(model.cfg))`` uses the dynamo exporter (opset 18): the
TorchScript exporter silently miscompiles ``index_add`` (docs/architecture.md, "Traps measured
on these machines"), and the graph holds gathers only. Inputs are ``feats`` (N, F) float32 and
the int64 tables of :func:`railseg.net.voxels.input_names`; the output is ``logits`` (N, K).
The point axis ``n_points`` and each scale's voxel axis ``v_s`` are dynamic.

``metadata_props`` (:mod:`railseg.net.metadata`):
format version, preset, class names, LAS codes, voxel sizes, feature order, input names and
the model config. The file is written atomically (temporary file, then rename).
"""

from __future__ import annotations

import contextlib
import io
import logging
import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import onnx
import torch
from torch import Tensor, nn

from railseg.io.atomic import atomic_path
from railseg.net.config import NetConfig
from railseg.net.inputs import point_features
from railseg.net.metadata import model_metadata
from railseg.net.model import PointVoxelNet, folded, model_tables


class _Positional(nn.Module):
    """The model with its tables as positional inputs (what the exporter traces)."""

    def __init__(self, model: PointVoxelNet) -> None:
        super().__init__()
        self.model = model

    def forward(self, feats: Tensor, *tables: Tensor) -> Tensor:
        return self.model.forward_positional(feats, *tables)


def _dynamic_shapes(names: list[str]) -> tuple[dict, tuple[dict, ...]]:
    dim = torch.export.Dim
    n = dim("n_points", min=1)
    voxel = {}
    per_table = []
    for name in names:
        kind, s = name.rsplit("_", 1)
        if kind == "p2v":
            per_table.append({0: n})
        else:
            voxel.setdefault(s, dim(f"v_{s}", min=1))
            per_table.append({0: voxel[s]})
    return {0: n}, tuple(per_table)


def _tensor(a: np.ndarray | Tensor, dtype: torch.dtype) -> Tensor:
    return a.to(dtype) if isinstance(a, Tensor) else torch.from_numpy(np.asarray(a)).to(dtype)


def example_inputs(cfg: NetConfig, n: int = 2000, seed: int = 0) -> dict[str, np.ndarray]:
    """Feeds for tracing: ``n`` seeded random points in a 40 m box (several voxels per scale)."""
    rng = np.random.default_rng(seed)
    xyz = (rng.random((n, 3)) * [40.0, 40.0, 8.0] - [20.0, 20.0, 0.0]).astype(np.float32)
    return {"feats": point_features(xyz), **model_tables(cfg, xyz)}


def export_onnx(
    model: PointVoxelNet,
    path: Path | str,
    example_inputs: Mapping[str, np.ndarray | Tensor],
    metadata: Mapping[str, str] | None = None,
) -> None:
    """Write ``model`` as ONNX to ``path`` (``example_inputs``: ``feats`` and the tables, as
    :func:`example_inputs` gives; the exported axes stay dynamic).

    ``metadata`` adds entries (a model card, say) to the standard ``metadata_props``.
    """
    names = model.names
    small = [k for k in ["feats", *names] if len(example_inputs[k]) < 2]
    if small:  # torch.export specialises axes of size 0 or 1 (they would not stay dynamic)
        raise ValueError(f"example inputs need >= 2 points and voxels per scale: {small}")
    args = (
        _tensor(example_inputs["feats"], torch.float32),
        *(_tensor(example_inputs[k], torch.int64) for k in names),
    )
    net = folded(model)  # BatchNorms folded into the Linears; ``model`` is left as it was
    quiet = logging.getLogger("torch.onnx")  # "torchvision is not installed" and the like
    level = quiet.level
    quiet.setLevel(logging.ERROR)
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        program = torch.onnx.export(
            _Positional(net),
            args,
            dynamo=True,
            opset_version=18,
            input_names=["feats", *names],
            output_names=["logits"],
            dynamic_shapes=_dynamic_shapes(names),
            verbose=False,
        )
    quiet.setLevel(level)
    proto = program.model_proto
    for key, value in {**model_metadata(model.cfg), **(metadata or {})}.items():
        entry = proto.metadata_props.add()
        entry.key, entry.value = key, str(value)
    with atomic_path(path) as tmp:
        onnx.save(proto, str(tmp))
