"""Gather-only building blocks of the point-voxel network (pure PyTorch, ONNX friendly).

Every reduction over points or voxels is a gather through a precomputed, padded index table
(:mod:`railseg.net.voxels`) followed by a dense sum: there is no scatter, ``index_add`` or
``scatter_reduce`` in a forward pass, because the TorchScript exporter turns ``index_add`` into
a scatter that overwrites duplicates and onnxruntime's threaded scatter reductions raced
(docs/architecture.md, "Traps measured on these machines").
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


def padded(x: Tensor) -> Tensor:
    """``x`` (R, C) with one zero row appended: the row that pad indices point to."""
    return torch.cat([x, x.new_zeros((1, x.shape[1]))], dim=0)


def masked_mean(x: Tensor, table: Tensor) -> Tensor:
    """Mean of the rows of ``x`` (R, C) listed in each row of ``table`` (V, W), pad R.

    The pad row is zero, so the sum is a gather and a sum; the count ignores pads.
    """
    g = padded(x)[table]  # (V, W, C)
    count = (table < x.shape[0]).sum(dim=1, keepdim=True).clamp(min=1).to(x.dtype)
    return g.sum(dim=1) / count


class Unit(nn.Sequential):
    """Linear, BatchNorm, ReLU on (rows, channels): the per-point and per-voxel MLP step."""

    def __init__(self, c_in: int, c_out: int) -> None:
        super().__init__(nn.Linear(c_in, c_out, bias=False), nn.BatchNorm1d(c_out), nn.ReLU())


class SubMConv(nn.Module):
    """Submanifold 3x3x3 convolution: a gather over the (V, 27) neighbour table + a Linear.

    Only occupied voxels are outputs and inputs (the pad row is zero), as in a sparse
    submanifold convolution; weights are one (27 * c_in, c_out) matrix.
    """

    def __init__(self, c_in: int, c_out: int) -> None:
        super().__init__()
        self.linear = nn.Linear(27 * c_in, c_out, bias=False)

    def forward(self, x: Tensor, nbr: Tensor) -> Tensor:
        """(V, c_in) voxel features and (V, 27) neighbours -> (V, c_out)."""
        g = padded(x)[nbr]  # (V, 27, c_in)
        return self.linear(g.flatten(1))


class ConvBlock(nn.Module):
    """Residual block: x + BN(SubMConv(x)), then ReLU."""

    def __init__(self, c: int) -> None:
        super().__init__()
        self.conv = SubMConv(c, c)
        self.norm = nn.BatchNorm1d(c)

    def forward(self, x: Tensor, nbr: Tensor) -> Tensor:
        """(V, c) -> (V, c) over the neighbour table ``nbr`` (V, 27)."""
        return torch.relu(x + self.norm(self.conv(x, nbr)))


class Scale(nn.Module):
    """One scale: pool into voxels, convolve, and fuse back into every point.

    ``pool`` pools the previous level (points at scale 0, child voxels above) by a masked mean
    over the member/children table; the voxel features go through ``blocks`` residual
    submanifold convolutions; the fusion adds a projection of each point's voxel feature
    (a gather by point->voxel id) to a mix of the point's own features, so thin objects keep
    point-level detail at a coarse voxel; ``head`` gives this scale's voxel logits.
    """

    def __init__(self, c_prev: int, width: int, blocks: int, point_width: int, k: int) -> None:
        super().__init__()
        self.down = Unit(c_prev, width)
        self.blocks = nn.ModuleList(ConvBlock(width) for _ in range(blocks))
        self.up = nn.Linear(width, point_width, bias=False)
        self.mix = nn.Linear(point_width, point_width, bias=False)
        self.norm = nn.BatchNorm1d(point_width)
        self.head = nn.Linear(width, k)

    def forward(
        self, h: Tensor, src: Tensor, pool: Tensor, nbr: Tensor | None, p2v: Tensor
    ) -> tuple[Tensor, Tensor, Tensor]:
        """Points ``h`` (N, P), previous level ``src``; -> new points, voxels, voxel logits."""
        v = self.down(masked_mean(src, pool))
        for block in self.blocks:
            assert nbr is not None, "a scale with convolutions needs its neighbour table"
            v = block(v, nbr)
        fused = self.norm(self.mix(h) + self.up(v)[p2v])
        return h + torch.relu(fused), v, self.head(v)
