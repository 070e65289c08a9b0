"""Architecture and tiling settings of the segmentation network, free of torch.

:class:`NetConfig` is a config section; :data:`PRESETS` holds ``als`` (airborne tiles) and
``scan`` (train-LiDAR scans), one architecture with the same five classes. The runtime reads it
back from the ONNX metadata without importing torch.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from railseg.classes import NUM_CLASSES
from railseg.net.columns import MastColumnConfig
from railseg.net.inputs import FEATURES, ScanFrame
from railseg.net.readings import IntensityNorm, ReturnsUse
from railseg.net.voxels import size_ratios
from railseg.section import Section


class NetConfig(Section):
    """Architecture and tiling of one preset; stored as JSON in the ONNX metadata."""

    preset: Literal["als", "scan"] = "als"
    voxel_sizes: tuple[float, ...] = (0.2, 0.6, 1.8, 5.4)  # m, finest first, integer ratios
    widths: tuple[int, ...] = (16, 24, 32, 32)  # voxel channels per scale
    blocks: tuple[int, ...] = (0, 1, 1, 1)  # submanifold conv blocks per scale
    point_width: int = 24
    max_per_voxel: int = 4  # points pooled per finest voxel (the rest still get its feature)
    num_features: int = len(FEATURES)
    num_classes: int = NUM_CLASSES
    seed: int = 0  # initial weights
    # inference block edge (m) and overlap on each side (probabilities averaged): a block of
    # 45 + 2 x 2.5 m spans the 50 m that training crops (25-40 m) and validation windows come
    # near; 110 m blocks put the model at coordinates it never saw in training and cost 0.05
    # mIoU on held-out tiles (bench/results/net_blocks.md)
    block_m: float = 45.0
    overlap_m: float = 2.5
    # block grids run on an input wider than one block, each shifted by block_m / grids in x
    # and y, probabilities averaged: a point's label no longer hangs on where the one grid
    # cuts (docs/network.md, "Two block grids"). Models exported before this field ran one.
    grids: int = Field(1, ge=1, le=4)
    # intensity feature: "raw" (counts / 65535) or "median" (divided by twice the median of
    # the crop or block: independent of the sensor's scale; railseg.net.inputs). Models
    # exported before this field read "raw", as they were trained.
    intensity: IntensityNorm = "raw"
    # scan models: "sensor" (the scan as written; models exported before this field) or
    # "level" (heights above the track bed ahead: any mounting height and pitch alike;
    # railseg.net.inputs.model_frame)
    frame: ScanFrame = "sensor"
    # return numbers: "read" (models exported before this field) or "ignore" (their two
    # features always zero: surveys number returns in their own ways; railseg.net.inputs)
    returns: ReturnsUse = "read"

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
    "als": NetConfig(preset="als", intensity="median", grids=2),
    # scans are sparse far out (a voxel per point at every fine scale): coarser voxels and
    # a narrower point branch keep one 64x1024 scan within the 10 Hz budget (bench/speed/net.py)
    "scan": NetConfig(
        preset="scan",
        voxel_sizes=(0.3, 0.9, 2.7, 8.1),
        widths=(16, 16, 32, 32),
        point_width=16,
        block_m=400.0,
    ),
}


def conv_scales(cfg: NetConfig) -> tuple[bool, ...]:
    """Which scales convolve (and need a neighbour table)."""
    return tuple(b > 0 for b in cfg.blocks)


class NetRunConfig(Section):
    model: Path | None = Field(
        None,
        description="ONNX model of --method net (default: the shipped railseg/models/als.onnx)",
    )
    agree_confidence: float = Field(
        0.5,
        ge=0.0,
        le=1.0,
        description="the teacher's points counted in the agreement: its 'other' points and the "
        "railway points it gives at least this confidence",
    )
    auto_min_probability: float = Field(
        0.8,
        ge=0.0,
        le=1.0,
        description="--method auto: the network's railway labels of a lower probability take "
        "the teacher's labels",
    )
    columns: MastColumnConfig = Field(
        default_factory=MastColumnConfig,
        description="ALS masts completed up their column (railseg/net/columns.py)",
    )
    threads: int | None = Field(
        None,
        ge=1,
        le=256,
        description="onnxruntime intra-op threads per process, in every command (unset: the "
        "cores available, shared among the workers: railseg/threads.py)",
    )
