"""The segmentation network: the 3D branch of 2DPASS in pure PyTorch, gathers only.

Interface (kept stable for the training code):

- :class:`NetConfig` (a config :class:`~railseg.section.Section`) and :data:`PRESETS`
  (``als`` for airborne tiles, ``scan`` for train-LiDAR scans: the same five classes),
  defined in the torch-free :mod:`railseg.net.config` and importable from here;
- :func:`model_tables(cfg, xyz) <model_tables>`: the named int64 tables for model-frame points;
- :func:`build_model(cfg) <build_model>` -> :class:`PointVoxelNet`, seeded by ``cfg.seed``
  (same seed, same initial weights, whatever the global RNG state);
- ``PointVoxelNet.forward(feats, **tables) -> logits``: ``feats`` (N, F) float32 from
  :func:`railseg.net.inputs.point_features`, ``tables`` the int64 tensors of
  :meth:`railseg.net.voxels.VoxelTables.as_inputs` (names from
  :func:`railseg.net.voxels.input_names`), logits (N, K).

Architecture: a point MLP; per scale (finest first) a masked-mean pooling of the previous
level into voxels (points into the finest voxels, child voxels into their parents),
``blocks[s]`` residual submanifold 3x3x3 convolutions, and a point-voxel fusion that adds each
point's voxel feature to its own features; a multi-scale head classifies the concatenated
point features after every scale (one Linear, computed as a sum over the scales).
"""

from __future__ import annotations

import copy

import numpy as np
import torch
from torch import Tensor, nn

from railseg.net.config import PRESETS, NetConfig, conv_scales
from railseg.net.layers import Scale, Unit
from railseg.net.voxels import build_tables, input_names

__all__ = ["PRESETS", "NetConfig", "PointVoxelNet", "build_model", "conv_scales", "model_tables"]


class PointVoxelNet(nn.Module):
    """Point-voxel segmentation network (module docstring); logits (N, num_classes)."""

    def __init__(self, cfg: NetConfig) -> None:
        super().__init__()
        self.cfg = cfg
        p, k = cfg.point_width, cfg.num_classes
        self.names = input_names(len(cfg.voxel_sizes), conv_scales(cfg))
        self.point_in = nn.Sequential(Unit(cfg.num_features, p), Unit(p, p))
        prev = [p, *cfg.widths[:-1]]
        self.scales = nn.ModuleList(
            Scale(c, w, b, p) for c, w, b in zip(prev, cfg.widths, cfg.blocks, strict=True)
        )
        self.head = nn.Linear(p * len(cfg.widths), k)

    def forward(self, feats: Tensor, **tables: Tensor) -> Tensor:
        """(N, F) features and the named int64 tables -> (N, K) logits."""
        h = self.point_in(feats)
        src = h
        p = self.cfg.point_width
        w = self.head.weight
        logits = None
        for s, scale in enumerate(self.scales):
            pool = tables["members_0"] if s == 0 else tables[f"children_{s}"]
            h, src = scale(h, src, pool, tables.get(f"nbr_{s}"), tables[f"p2v_{s}"])
            # the head over the concatenated scales, as a sum of one product per scale: the
            # (N, P * S) concatenation was a sixth of onnxruntime's time on a scan
            part = h @ w[:, s * p : (s + 1) * p].T
            logits = part if logits is None else logits + part
        return logits + self.head.bias

    def forward_positional(self, feats: Tensor, *tables: Tensor) -> Tensor:
        """:meth:`forward` with the tables in :func:`input_names` order (for export)."""
        return self.forward(feats, **dict(zip(self.names, tables, strict=True)))


def folded(model: PointVoxelNet) -> PointVoxelNet:
    """An eval-mode copy with every BatchNorm folded into its Linear (what is exported)."""
    out = copy.deepcopy(model).eval()
    for m in out.modules():
        if hasattr(m, "fold") and m is not out:
            m.fold()
    return out


def model_tables(cfg: NetConfig, xyz: np.ndarray) -> dict[str, np.ndarray]:
    """The named int64 tables this config's model consumes, for (N, 3) model-frame points."""
    return build_tables(xyz, cfg.voxel_sizes, cfg.max_per_voxel, conv_scales(cfg)).as_inputs()


def build_model(cfg: NetConfig) -> PointVoxelNet:
    """A freshly initialised :class:`PointVoxelNet`; weights depend only on ``cfg.seed``."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(cfg.seed)
        return PointVoxelNet(cfg)


def count_parameters(model: nn.Module) -> int:
    """Number of trainable parameters."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)
