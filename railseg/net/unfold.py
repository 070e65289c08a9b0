"""Trainable weights back from an exported network, to fine-tune a shipped model.

An exported graph holds the *folded* network (:func:`railseg.net.model.folded`): every
BatchNorm is merged into the Linear before it. :func:`model_from_onnx` puts those weights into
a fresh :class:`~railseg.net.model.PointVoxelNet` whose BatchNorms are identities (weight 1,
bias the folded shift, running mean 0, running variance ``1 - eps``), so that in eval mode it
computes what the graph computes. Fine-tuning such a model keeps its BatchNorms in eval mode
(``RailSegModule(freeze_norm=True)``): batch statistics of one crop would undo the identity.

The file's metadata is checked as for inference (:class:`~railseg.net.runtime.OnnxSegmenter`:
format, feature order, classes, inputs), and the recovered model against that onnxruntime
session on seeded example points; a graph whose weights do not map back (another
architecture, an edited file) is an :class:`~railseg.errors.InputError`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
import torch
from onnx import numpy_helper
from torch import nn

from railseg.errors import InputError
from railseg.net.model import PointVoxelNet, build_model
from railseg.net.runtime import OnnxSegmenter

_TOLERANCE = 1e-3  # max |logit difference| between the recovered model and the graph


def _identity_norm(norm: nn.Module, bias: np.ndarray) -> None:
    """Make an eval-mode BatchNorm1d the identity plus ``bias``."""
    assert isinstance(norm, nn.BatchNorm1d)
    with torch.no_grad():
        norm.weight.fill_(1.0)
        norm.bias.copy_(torch.from_numpy(bias))
        norm.running_mean.zero_()
        norm.running_var.fill_(1.0 - norm.eps)


def _set(linear: nn.Linear, weight: np.ndarray) -> None:
    if tuple(weight.shape) != tuple(linear.weight.shape):
        raise ValueError(f"shape {weight.shape} for {tuple(linear.weight.shape)}")
    with torch.no_grad():
        linear.weight.copy_(torch.from_numpy(weight))


def _fill(model: PointVoxelNet, w: dict[str, np.ndarray], heads: list[np.ndarray]) -> None:
    """Copy the folded weights ``w`` (initializer names without ``model.``) into ``model``."""
    for i, unit in enumerate(model.point_in):
        _set(unit.linear, w[f"point_in.{i}.linear.weight"])
        _identity_norm(unit.norm, w[f"point_in.{i}.linear.bias"])
    for s, scale in enumerate(model.scales):
        pre = f"scales.{s}."
        _set(scale.down, w[pre + "down.weight"])
        _identity_norm(scale.down_norm, w[pre + "down_norm.shift"])
        for b, block in enumerate(scale.blocks):
            _set(block.conv.linear, w[f"{pre}blocks.{b}.conv.linear.weight"])
            _identity_norm(block.norm, w[f"{pre}blocks.{b}.conv.linear.bias"])
        _set(scale.up, w[pre + "up.weight"])
        _set(scale.mix, w[pre + "mix.weight"])
        _identity_norm(scale.norm, w[pre + "mix.bias"])
    if len(heads) != len(model.scales):
        raise ValueError(f"{len(heads)} head parts for {len(model.scales)} scales")
    with torch.no_grad():
        model.head.weight.copy_(torch.from_numpy(np.concatenate([h.T for h in heads], axis=1)))
        model.head.bias.copy_(torch.from_numpy(w["head.bias"]))


def _check(model: PointVoxelNet, seg: OnnxSegmenter) -> None:
    """The recovered model must give the graph's logits on seeded example points."""
    from railseg.net.export import example_inputs

    feeds = example_inputs(model.cfg, n=3000, seed=1)
    want = seg.session.run(["logits"], feeds)[0]
    with torch.no_grad():
        got = model(
            torch.from_numpy(feeds["feats"]),
            **{k: torch.from_numpy(v) for k, v in feeds.items() if k != "feats"},
        ).numpy()
    err = float(np.abs(got - want).max())
    if not err < _TOLERANCE:
        problem = f"weights do not map back to the network (logits differ by {err:.3g})"
        raise InputError(seg.path, problem)


def model_from_onnx(path: Path | str) -> PointVoxelNet:
    """The network of a railseg ONNX file as a trainable torch model (module docstring), in
    eval mode, with the :class:`NetConfig` of the file's metadata."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "no such model file")
    try:
        proto = onnx.load(str(path))
    except Exception as exc:  # noqa: BLE001 - protobuf and decode errors alike
        raise InputError(path, f"not a railseg ONNX model ({type(exc).__name__})") from None
    seg = OnnxSegmenter(path, threads=1)  # metadata checked; its config and session
    weights = {
        i.name.removeprefix("model."): numpy_helper.to_array(i).astype(np.float32)
        for i in proto.graph.initializer
    }
    # the head is exported as one transposed (point_width, classes) part per scale, in order
    heads = [
        weights[k] for k in sorted((k for k in weights if k.split("_")[0] == "permute"), key=_order)
    ]
    model = build_model(seg.cfg).eval()
    try:
        _fill(model, weights, heads)
    except (KeyError, ValueError) as exc:
        raise InputError(path, f"weights do not map back to the network ({exc})") from None
    _check(model, seg)
    return model


def _order(name: str) -> int:
    """``permute`` -> 0, ``permute_3`` -> 3 (the exporter's names in trace order)."""
    _, _, n = name.partition("_")
    return int(n) if n else 0
