"""ALS quality of ONNX models when the file's intensity scale is not the training data's.

Sensors and processing chains write intensity at very different scales (8-bit counts stretched
to 16 bits, gain-corrected or not). Each model labels the ``*_input`` copy of every tile of the
``--tiles`` folders with its intensities multiplied by each ``--gains`` factor (clipped to
65535), and with no intensity at all ("none": every count 0). Pooled IoU per class against the
truth tile, every point once, as ``bench.quality.net`` scores it.

    python -m bench.quality.net_intensity --model new=railseg/models/als.onnx \\
        --tiles bench/data/dev_7301 bench/data/dev_7302r --name net_intensity
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

from bench.paths import write_report
from railseg.classes import NAMES, RAILWAY_INDICES
from railseg.io.las import read_tile
from railseg.metrics import new_metric
from railseg.net.runtime import OnnxSegmenter, tile_attributes
from railseg.net.sources import list_tiles, read_als_truth


def scaled(values: np.ndarray | None, gain: str) -> np.ndarray | None:
    """Intensities times ``gain`` ("none": all zero), clipped to the LAS range."""
    if values is None:
        return None
    if gain == "none":
        return np.zeros_like(values)
    v = np.round(values.astype(np.float64) * float(gain))
    return np.clip(v, 0, 65535).astype(values.dtype)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", nargs="+", required=True, help="NAME=MODEL.onnx")
    ap.add_argument("--tiles", type=Path, nargs="+", required=True)
    ap.add_argument("--gains", nargs="+", default=["0.25", "0.5", "1", "1.5", "2", "none"])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--name", default="net_intensity")
    a = ap.parse_args()
    models = {}
    for spec in a.model:
        name, _, path = spec.partition("=")
        models[name] = OnnxSegmenter(Path(path), threads=a.threads, preset="als")
    metrics = {(m, g): new_metric() for m in models for g in a.gains}
    tiles = [t for folder in a.tiles for t in list_tiles(folder, truth=True)]
    for truth_path in tiles:
        inp = truth_path.with_name(truth_path.name.replace(".laz", "_input.laz"))
        tile = read_tile(inp if inp.exists() else truth_path, keep_records=True)
        truth = torch.from_numpy(read_als_truth(truth_path).labels.astype(np.int64))
        attrs = tile_attributes(tile)
        for g in a.gains:
            b = dict(attrs, intensity=scaled(attrs["intensity"], g))
            for m, seg in models.items():
                pred = seg.predict(tile.local_xyz(), **b, source=str(inp))[0]
                metrics[m, g].update(torch.from_numpy(pred.astype(np.int64)), truth)
        print(f"{truth_path.parent.name}/{truth_path.name} done", flush=True)
    rw = list(RAILWAY_INDICES)
    lines = [
        f"# {a.name}",
        "",
        f"`python -m bench.quality.net_intensity {' '.join(sys.argv[1:])}`",
        "",
        f"{len(tiles)} tiles of {', '.join(f.name for f in a.tiles)}; pooled IoU "
        f"{' / '.join(NAMES[i] for i in rw)}, then railway mIoU",
        "",
        "| model | "
        + " | ".join(f"intensity × {g}" if g != "none" else "no intensity" for g in a.gains)
        + " |",
        "|---|" + "---|" * len(a.gains),
    ]
    for m in models:
        cells = []
        for g in a.gains:
            iou = metrics[m, g].compute().numpy()
            cells.append(" / ".join(f"{iou[i]:.2f}" for i in rw) + f" — **{iou[rw].mean():.3f}**")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    write_report(a.name, lines)


if __name__ == "__main__":
    main()
