"""The segmentation network: the 3D branch of 2DPASS in pure PyTorch, gathers only.

Interface (kept stable for the training code):

- :class:`NetConfig` (a config :class:`~railseg.section.Section`) and :data:`PRESETS`
  (``als`` for airborne tiles, ``scan`` for train-LiDAR scans: the same five classes);
- :func:`build_model(cfg) <build_model>` -> :class:`PointVoxelNet`, seeded by ``cfg.seed``
  (same seed, same initial weights, whatever the global RNG state);
- ``PointVoxelNet.forward(feats, **tables) -> logits``: ``feats`` (N, F) float32 from
  :func:`railseg.net.inputs.point_features`, ``tables`` the int64 tensors of
  :meth:`railseg.net.voxels.VoxelTables.as_inputs` (names from
  :func:`railseg.net.voxels.input_names`), logits (N, K).

Architecture: a point MLP; per scale (finest first) a masked-mean pooling of the previous
level into voxels (points into the finest voxels, child voxels into their parents),
``blocks[s]`` residual submanifold 3x3x3 convolutions, and a point-voxel fusion that adds each
point's voxel feature to its own features; a multi-scale head sums the point classifier and
every scale's voxel classifier gathered to the points.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import torch
from pydantic import model_validator
from torch import Tensor, nn

from railseg.classes import NUM_CLASSES
from railseg.net.inputs import FEATURES
from railseg.net.layers import Scale, Unit
from railseg.net.voxels import build_tables, input_names, size_ratios
from railseg.section import Section


class NetConfig(Section):
    """Architecture and tiling of one preset; stored as JSON in the ONNX metadata."""

    preset: Literal["als", "scan"] = "als"
    voxel_sizes: tuple[float, ...] = (0.2, 0.6, 1.8, 5.4)  # m, finest first, integer ratios
    widths: tuple[int, ...] = (16, 32, 32, 32)  # voxel channels per scale
    blocks: tuple[int, ...] = (0, 1, 1, 1)  # submanifold conv blocks per scale
    point_width: int = 32
    max_per_voxel: int = 8  # points pooled per finest voxel (the rest still get its feature)
    num_features: int = len(FEATURES)
    num_classes: int = NUM_CLASSES
    seed: int = 0  # initial weights
    block_m: float = 100.0  # inference block edge (m) for large inputs
    overlap_m: float = 5.0  # overlap on each side of a block; probabilities are averaged

    @model_validator(mode="after")
    def _consistent(self) -> NetConfig:
        n = len(self.voxel_sizes)
        if n == 0 or len(self.widths) != n or len(self.blocks) != n:
            raise ValueError("voxel_sizes, widths and blocks need one entry per scale")
        size_ratios(self.voxel_sizes)
        if self.num_features != len(FEATURES):
            raise ValueError(f"num_features must be {len(FEATURES)} (railseg.net.inputs)")
        if self.num_classes != NUM_CLASSES:
            raise ValueError(f"num_classes must be {NUM_CLASSES} (railseg.classes)")
        return self


PRESETS: dict[str, NetConfig] = {
    "als": NetConfig(preset="als"),
    "scan": NetConfig(preset="scan", max_per_voxel=16, block_m=400.0),
}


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
            Scale(c, w, b, p, k) for c, w, b in zip(prev, cfg.widths, cfg.blocks, strict=True)
        )
        self.head = nn.Linear(p, k)

    def forward(self, feats: Tensor, **tables: Tensor) -> Tensor:
        """(N, F) features and the named int64 tables -> (N, K) logits."""
        h = self.point_in(feats)
        src = h
        logits = []
        for s, scale in enumerate(self.scales):
            pool = tables["members_0"] if s == 0 else tables[f"children_{s}"]
            p2v = tables[f"p2v_{s}"]
            h, src, vlog = scale(h, src, pool, tables.get(f"nbr_{s}"), p2v)
            logits.append(vlog[p2v])
        out = self.head(h)
        for lg in logits:
            out = out + lg
        return out

    def forward_positional(self, feats: Tensor, *tables: Tensor) -> Tensor:
        """:meth:`forward` with the tables in :func:`input_names` order (for export)."""
        return self.forward(feats, **dict(zip(self.names, tables, strict=True)))


def conv_scales(cfg: NetConfig) -> tuple[bool, ...]:
    """Which scales convolve (and need a neighbour table)."""
    return tuple(b > 0 for b in cfg.blocks)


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
