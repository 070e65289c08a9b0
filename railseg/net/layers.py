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


def take(x: Tensor, index: Tensor) -> Tensor:
    """Rows of ``x`` (R, C) at ``index`` (any shape) -> index.shape + (C,).

    ``index_select`` on a flat index exports to ONNX ``Gather`` (axis 0); ``x[index]``
    exports to ``GatherND``, which took half of onnxruntime's time.
    """
    return torch.index_select(x, 0, index.reshape(-1)).reshape(*index.shape, x.shape[1])


def masked_mean(x: Tensor, table: Tensor) -> Tensor:
    """Mean of the rows of ``x`` (R, C) listed in each row of ``table`` (V, W), pad R.

    The pad row is zero, so the sum is a gather and a sum; the count ignores pads.
    """
    g = take(padded(x), table)  # (V, W, C)
    count = (table < x.shape[0]).sum(dim=1, keepdim=True).clamp(min=1).to(x.dtype)
    return g.sum(dim=1) / count


def fold_norm(linear: nn.Linear, norm: nn.BatchNorm1d | nn.Identity) -> nn.Linear:
    """``linear`` followed by eval-mode ``norm`` as one Linear with a bias (for export)."""
    if isinstance(norm, nn.Identity):
        return linear
    scale = norm.weight / torch.sqrt(norm.running_var + norm.eps)
    shift = norm.bias - norm.running_mean * scale
    out = nn.Linear(linear.in_features, linear.out_features, bias=True)
    with torch.no_grad():
        out.weight.copy_(linear.weight * scale[:, None])
        bias = linear.bias * scale if linear.bias is not None else 0.0
        out.bias.copy_(bias + shift)
    return out


class Unit(nn.Module):
    """Linear, BatchNorm, ReLU on (rows, channels): the per-point MLP step."""

    def __init__(self, c_in: int, c_out: int) -> None:
        super().__init__()
        self.linear = nn.Linear(c_in, c_out, bias=False)
        self.norm: nn.Module = nn.BatchNorm1d(c_out)

    def forward(self, x: Tensor) -> Tensor:
        """(R, c_in) -> (R, c_out)."""
        return torch.relu(self.norm(self.linear(x)))

    def fold(self) -> None:
        """Fold the (eval-mode) BatchNorm into the Linear."""
        self.linear, self.norm = fold_norm(self.linear, self.norm), nn.Identity()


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
        g = take(padded(x), nbr)  # (V, 27, c_in)
        return self.linear(g.flatten(1))


class ConvBlock(nn.Module):
    """Residual block: x + BN(SubMConv(x)), then ReLU."""

    def __init__(self, c: int) -> None:
        super().__init__()
        self.conv = SubMConv(c, c)
        self.norm: nn.Module = nn.BatchNorm1d(c)

    def forward(self, x: Tensor, nbr: Tensor) -> Tensor:
        """(V, c) -> (V, c) over the neighbour table ``nbr`` (V, 27)."""
        return torch.relu(x + self.norm(self.conv(x, nbr)))

    def fold(self) -> None:
        """Fold the (eval-mode) BatchNorm into the convolution's Linear."""
        self.conv.linear, self.norm = fold_norm(self.conv.linear, self.norm), nn.Identity()


class Scale(nn.Module):
    """One scale: pool into voxels, convolve, and fuse back into every point.

    The previous level (points at scale 0, child voxels above) is projected to this scale's
    width and pooled by a masked mean over the member/children table (projection and mean
    commute; projecting first makes the gather narrower), then BatchNorm and ReLU; the voxels
    go through ``blocks`` residual submanifold convolutions; the fusion adds a projection of
    each point's voxel feature (a gather by point->voxel id) to a mix of the point's own
    features, so thin objects keep point-level detail at a coarse voxel. The network's head
    classifies the fused point features of all scales together.
    """

    def __init__(self, c_prev: int, width: int, blocks: int, point_width: int) -> None:
        super().__init__()
        self.down = nn.Linear(c_prev, width, bias=False)
        self.down_norm: nn.Module = nn.BatchNorm1d(width)
        self.blocks = nn.ModuleList(ConvBlock(width) for _ in range(blocks))
        self.up = nn.Linear(width, point_width, bias=False)
        self.mix = nn.Linear(point_width, point_width, bias=False)
        self.norm: nn.Module = nn.BatchNorm1d(point_width)

    def forward(
        self, h: Tensor, src: Tensor, pool: Tensor, nbr: Tensor | None, p2v: Tensor
    ) -> tuple[Tensor, Tensor]:
        """Points ``h`` (N, P), previous level ``src``; -> fused points, voxels."""
        v = torch.relu(self.down_norm(masked_mean(self.down(src), pool)))
        for block in self.blocks:
            assert nbr is not None, "a scale with convolutions needs its neighbour table"
            v = block(v, nbr)
        h = h + torch.relu(self.norm(self.mix(h) + take(self.up(v), p2v)))
        return h, v

    def fold(self) -> None:
        """Fold the (eval-mode) BatchNorms into the Linears (norm(a + b) = a*s + t + b*s)."""
        if isinstance(self.norm, nn.BatchNorm1d):
            scale = self.norm.weight / torch.sqrt(self.norm.running_var + self.norm.eps)
            with torch.no_grad():
                self.up.weight.mul_(scale[:, None])
            self.mix, self.norm = fold_norm(self.mix, self.norm), nn.Identity()
        if isinstance(self.down_norm, nn.BatchNorm1d):
            scale = self.down_norm.weight / torch.sqrt(
                self.down_norm.running_var + self.down_norm.eps
            )
            shift = self.down_norm.bias - self.down_norm.running_mean * scale
            with torch.no_grad():  # the mean commutes with the scale; the shift stays after it
                self.down.weight.mul_(scale[:, None])
            self.down_norm = _Shift(shift.detach())


class _Shift(nn.Module):
    """Adds a constant per channel (what is left of a BatchNorm folded through a mean)."""

    def __init__(self, shift: Tensor) -> None:
        super().__init__()
        self.register_buffer("shift", shift.clone())

    def forward(self, x: Tensor) -> Tensor:
        return x + self.shift
