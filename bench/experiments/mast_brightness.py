"""Does the ALS network find masts whatever their brightness? A stress test on truth tiles.

Masts return brighter or darker than their surroundings with their material (galvanised or
painted steel, weathered concrete) and the sensor's wavelength; this generator's masts sit at
about 1.2 times the median intensity of their tile. For each factor, every truth mast point's
intensity is set to that factor times the tile's median (positive) intensity, with a 10 %
spread, and the pooled mast IoU of each model over the folders' input tiles is printed
(everything else as read; the tiles are never written).

    python -m bench.experiments.mast_brightness --models I=railseg/models/als.onnx \\
        --tiles bench/data/ood/columns
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import laspy
import numpy as np

from bench.paths import write_report
from railseg.classes import MAST
from railseg.net.runtime import OnnxSegmenter
from railseg.net.sources import list_tiles, read_als_truth

FACTORS = (0.3, 0.5, 1.0, 2.0, 3.0)


def mast_iou(seg: OnnxSegmenter, tiles: list[Path], factor: float | None) -> float:
    """Pooled mast IoU over ``tiles`` (truth paths) with masts at ``factor`` x the median."""
    tp = fp = fn = 0
    for k, truth_path in enumerate(tiles):
        las = laspy.read(truth_path.with_name(truth_path.name.replace(".laz", "_input.laz")))
        truth = read_als_truth(truth_path).labels
        xyz = np.column_stack([las.x, las.y, las.z])
        xyz = (xyz - xyz.min(axis=0)).astype(np.float32)
        it = np.asarray(las.intensity).astype(np.float64)
        if factor is not None:
            mast = truth == MAST
            rng = np.random.default_rng(k)
            spread = np.exp(rng.normal(0.0, 0.1, int(mast.sum())))
            it[mast] = factor * np.median(it[it > 0]) * spread
        pred, _ = seg.predict(xyz, np.clip(it, 0, 65535).astype(np.uint16))
        tp += int(np.sum((pred == MAST) & (truth == MAST)))
        fp += int(np.sum((pred == MAST) & (truth != MAST) & (truth != 255)))
        fn += int(np.sum((pred != MAST) & (truth == MAST)))
    return tp / max(tp + fp + fn, 1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", required=True, help="NAME=MODEL.onnx")
    ap.add_argument("--tiles", type=Path, nargs="+", required=True, help="folders of truth tiles")
    ap.add_argument("--name", default="mast_brightness")
    a = ap.parse_args()
    tiles = [t for folder in a.tiles for t in list_tiles(folder, truth=True)]
    head = ["as generated", *(f"{f:g} x median" for f in FACTORS)]
    lines = [
        f"# {a.name}",
        "",
        f"`python -m bench.experiments.mast_brightness {' '.join(sys.argv[1:])}`",
        "",
        f"Pooled mast IoU over {len(tiles)} tiles, masts set to a factor of the tile's median "
        "intensity.",
        "",
        "| model | " + " | ".join(head) + " |",
        "|---|" + "---|" * len(head),
    ]
    for spec in a.models:
        name, path = spec.split("=", 1)
        seg = OnnxSegmenter(path, threads=2, preset="als")
        row = [mast_iou(seg, tiles, None), *(mast_iou(seg, tiles, f) for f in FACTORS)]
        lines.append(f"| {name} | " + " | ".join(f"{v:.3f}" for v in row) + " |")
        print(lines[-1], flush=True)
    write_report(a.name, lines)


if __name__ == "__main__":
    main()
