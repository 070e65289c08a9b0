"""Multi-scale sparse voxel tables for the point-voxel network, built in numpy.

They live outside the exported graph, so the graph holds only gathers (no scatter, whose
results raced in onnxruntime: docs/architecture.md, "Traps measured on these machines").

``build_tables(xyz, voxel_sizes, max_per_voxel)`` gives, per scale ``s`` (finest first):

- ``p2v_s`` (N,): the voxel of every point at scale ``s`` (voxel-to-point path: a gather);
- ``members_0`` (V0, M): up to M point indices per finest voxel, padded with N (the model
  appends a zero row to its point features, so a masked mean is a gather, a sum and a divide);
- ``children_s`` (V_s, R), s >= 1: the scale s-1 voxels inside each voxel, padded with V_{s-1};
  R = r**3 for the integer size ratio r between consecutive scales (grids are nested);
- ``nbr_s`` (V_s, 27): the submanifold 3x3x3 neighbours (offset index
  ``(dx+1)*9 + (dy+1)*3 + (dz+1)``, 13 is the voxel itself), padded with V_s; only for the
  scales flagged in ``conv_scales`` (default all), since a scale without convolutions needs none;
- ``parent_s`` (V_{s-1},), s >= 1: the scale s voxel of each scale s-1 voxel.

Scale 0 voxels are ``floor(xyz / voxel_sizes[0])``; coarser ones are those coordinates
floor-divided by the size ratios, so the grids nest. Voxels are hashed to packed integer keys
that are sorted (no dense grid: memory grows with the points, not with the area). Voxel ids
follow the sorted keys, so tables are deterministic.

Packed blocks (``segments``, :mod:`railseg.net.segments`) get the tables each block would get
alone, one after another: each block's grid starts where it would alone, and the blocks lie
side by side along x with empty voxels between them, so no voxel, child or neighbour is shared.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from railseg.errors import RailsegError
from railseg.net.segments import Segments

#: Neighbour offsets (27, 3) in the order of the ``nbr_s`` columns.
OFFSETS = np.array([(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)])
_MAX_BITS = 62


@dataclass
class VoxelTables:
    """The index tables of one point set (see the module docstring for their meaning)."""

    voxel_sizes: tuple[float, ...]
    p2v: list[np.ndarray] = field(default_factory=list)  # per scale (N,)
    members: np.ndarray = field(default_factory=lambda: np.zeros((0, 1), np.int64))
    children: list[np.ndarray] = field(default_factory=list)  # scales 1.. (V_s, R)
    nbr: list[np.ndarray | None] = field(default_factory=list)  # per scale (V_s, 27) or None
    parent: list[np.ndarray] = field(default_factory=list)  # scales 1.. (V_{s-1},)

    @property
    def num_voxels(self) -> list[int]:
        """Voxel count per scale."""
        return [len(self.members), *(len(c) for c in self.children)]

    def as_inputs(self) -> dict[str, np.ndarray]:
        """The named int64 arrays the model consumes (:func:`input_names` order)."""
        out = {f"p2v_{s}": a for s, a in enumerate(self.p2v)}
        out["members_0"] = self.members
        out |= {f"children_{s + 1}": a for s, a in enumerate(self.children)}
        out |= {f"nbr_{s}": a for s, a in enumerate(self.nbr) if a is not None}
        conv = tuple(a is not None for a in self.nbr)
        return {k: out[k] for k in input_names(len(self.voxel_sizes), conv)}


def input_names(n_scales: int, conv_scales: tuple[bool, ...] | None = None) -> list[str]:
    """Names of the table inputs for ``n_scales`` scales, in graph order.

    ``conv_scales`` flags the scales that convolve (and so take a ``nbr_s`` table).
    """
    conv = conv_scales if conv_scales is not None else (True,) * n_scales
    names = [f"p2v_{s}" for s in range(n_scales)] + ["members_0"]
    names += [f"children_{s}" for s in range(1, n_scales)]
    return names + [f"nbr_{s}" for s in range(n_scales) if conv[s]]


def size_ratios(voxel_sizes: tuple[float, ...]) -> list[int]:
    """Integer ratios between consecutive voxel sizes; an error unless the grids nest."""
    ratios = []
    for a, b in zip(voxel_sizes, voxel_sizes[1:], strict=False):
        r = round(b / a)
        if r < 1 or abs(b / a - r) > 1e-6:
            raise ValueError(f"voxel sizes must grow by integer ratios, got {a} -> {b}")
        ratios.append(r)
    return ratios


def pack_coords(coords: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """Packed int64 keys of non-negative (V, 3) coords (z least significant), bits per axis."""
    bits = [max(int(coords[:, k].max()) + 2, 2).bit_length() for k in range(3)]
    if sum(bits) > _MAX_BITS:
        raise RailsegError(f"point extent too large for the voxel size ({sum(bits)} key bits)")
    key = coords[:, 0] << (bits[1] + bits[2])
    key |= coords[:, 1] << bits[2]
    key |= coords[:, 2]
    return key, bits


def group_keys(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sorted unique keys, the group id of each element and the element order by group.

    One sort of packed (key, index) int64 values (a plain sort is ~15x faster than argsort);
    an argsort where they do not fit in 63 bits.
    """
    n = len(keys)
    ib = max(n - 1, 1).bit_length()
    kb = max(int(keys.max()), 1).bit_length() if n else 1
    if kb + ib <= 63:
        packed = (keys << ib) | np.arange(n, dtype=np.int64)
        packed.sort()
        order = packed & ((1 << ib) - 1)
        sk = packed >> ib
    else:
        order = np.argsort(keys, kind="stable")
        sk = keys[order]
    first = np.ones(n, bool)
    first[1:] = sk[1:] != sk[:-1]
    gid_sorted = np.cumsum(first) - 1
    gid = np.empty(n, np.int64)
    gid[order] = gid_sorted
    return sk[first], gid, order


def _ranked_table(gid: np.ndarray, order: np.ndarray, n_groups: int, width: int) -> np.ndarray:
    """(n_groups, width) table of element indices per group, first ``width`` by index, pad n."""
    n = len(gid)
    gs = gid[order]
    starts = np.searchsorted(gs, np.arange(n_groups))
    rank = np.arange(n) - starts[gs]
    keep = rank < width
    table = np.full((n_groups, width), n, np.int64)
    table[gs[keep], rank[keep]] = order[keep]
    return table


def neighbour_table(keys: np.ndarray, bits: list[int]) -> np.ndarray:
    """(V, 27) submanifold neighbours of sorted unique packed keys (coords >= 1), pad V.

    For each of the 9 (dx, dy) columns one ``searchsorted`` finds the z-1 neighbour's slot;
    the z, z+1 neighbours, when present, follow it in the sorted keys.
    """
    v = len(keys)
    out = np.empty((27, v), np.int64)  # row writes, one transpose at the end
    padded = np.append(keys, np.iinfo(np.int64).max)
    sx, sy = 1 << (bits[1] + bits[2]), 1 << bits[2]
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            q = keys + (dx * sx + dy * sy - 1)
            pos = np.searchsorted(keys, q)
            col = (dx + 1) * 9 + (dy + 1) * 3
            for dz in range(3):
                hit = padded[pos] == q + dz
                out[col + dz] = np.where(hit, pos, v)
                pos = pos + hit
    return np.ascontiguousarray(out.T)


def _side_by_side(cols: list[np.ndarray], span: int, segments: Segments) -> np.ndarray:
    """(N, 3) voxel coordinates of packed blocks: each block's own origin, then the blocks
    along x, ``stride`` voxels apart (a multiple of ``span``, two coarsest voxels to spare)."""
    g = segments.gid
    rel = [c - (segments.min(c) // span * span)[g] for c in cols]
    stride = (int(rel[0].max()) // span + 3) * span
    rel[0] = rel[0] + g * stride
    return np.column_stack(rel)


def build_tables(
    xyz: np.ndarray,
    voxel_sizes: tuple[float, ...],
    max_per_voxel: int,
    conv_scales: tuple[bool, ...] | None = None,
    segments: Segments | None = None,
) -> VoxelTables:
    """The :class:`VoxelTables` of (N, 3) points for nested voxel sizes (finest first).

    ``conv_scales`` (default: all) says which scales get a neighbour table; ``segments``
    packs blocks (module docstring).
    """
    xyz = np.asarray(xyz)
    ratios = size_ratios(tuple(voxel_sizes))
    out = VoxelTables(tuple(float(v) for v in voxel_sizes))
    n = len(xyz)
    if n == 0:
        raise RailsegError("no points: nothing to voxelise")
    cols = [
        np.floor(xyz[:, k].astype(np.float64) / voxel_sizes[0]).astype(np.int64) for k in range(3)
    ]
    span = int(np.prod(ratios)) if ratios else 1  # origin on a multiple of every scale
    if segments is None:
        coords = np.column_stack([c - (c.min() // span) * span for c in cols])
    else:
        coords = _side_by_side(cols, span, segments)
    for s in range(len(voxel_sizes)):
        if s > 0:
            coords = coords // ratios[s - 1]
        key, bits = pack_coords(coords + 1)
        ukeys, gid, order = group_keys(key)
        if s == 0:
            out.p2v.append(gid)
            out.members = _ranked_table(gid, order, len(ukeys), max_per_voxel)
        else:
            out.parent.append(gid)
            out.p2v.append(gid[out.p2v[-1]])
            out.children.append(_ranked_table(gid, order, len(ukeys), ratios[s - 1] ** 3))
        conv = conv_scales is None or conv_scales[s]
        out.nbr.append(neighbour_table(ukeys, bits) if conv else None)
        shift = [bits[1] + bits[2], bits[2], 0]
        mask = [(1 << b) - 1 for b in bits]
        coords = np.column_stack(
            [((ukeys >> sh) & m) - 1 for sh, m in zip(shift, mask, strict=True)]
        )
    return out
