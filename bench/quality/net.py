"""Held-out ALS quality of trained checkpoints through the shipped path, beside the teacher.

Each checkpoint is exported to ONNX (``railseg.net.export``) and run by onnxruntime on the
``*_input`` copy of every tile of each ``--tiles`` folder (the file a user would hold), the
way ``railseg segment --method net`` runs it: blocks with overlap, probabilities averaged,
masts completed up their column (``railseg.net.columns``).
The classical robust pipeline labels the same input files. Both are scored, every point once,
against the truth tile; IoU is pooled per folder.

    python -m bench.quality.net --ckpt a=runs/net_als/version_3/checkpoints/best.ckpt \\
        --tiles bench/data/exp16_test_7400 bench/data/heldout_7410_d10 --name exp_abc
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from bench.paths import RESULTS
from railseg.classes import NAMES, RAILWAY_INDICES
from railseg.config import Settings
from railseg.io.las import read_tile
from railseg.metrics import new_metric
from railseg.net.columns import complete_masts
from railseg.net.runtime import OnnxSegmenter
from railseg.net.sources import list_tiles, read_als_truth
from railseg.segment_tile import classify_tile


def export_ckpt(ckpt: Path, out: Path) -> Path:
    """``ckpt`` exported to ONNX at ``out`` (the module's own model and config)."""
    from railseg.net.export import example_inputs, export_onnx
    from railseg.net.module import model_from_checkpoint

    model = model_from_checkpoint(ckpt)
    export_onnx(model, out, example_inputs(model.cfg))
    return out


def pooled(folder: Path, label: object) -> np.ndarray:
    """Per-class IoU (K,) of ``label(tile) -> indices`` over every tile of ``folder``."""
    import torch

    metric = new_metric()
    for truth_path in list_tiles(folder, truth=True):
        inp = truth_path.with_name(truth_path.name.replace(".laz", "_input.laz"))
        tile = read_tile(inp if inp.exists() else truth_path, keep_records=True)
        pred = label(tile)
        truth = read_als_truth(truth_path).labels
        metric.update(
            torch.from_numpy(pred.astype(np.int64)), torch.from_numpy(truth.astype(np.int64))
        )
    return metric.compute().numpy()


def classical_label(tile: object) -> np.ndarray:
    """Indices of the classical robust pipeline (default settings) on a tile as read."""
    return classify_tile(tile, Settings())[0]


def network_label(seg: OnnxSegmenter, tile) -> np.ndarray:
    """``--method net``'s labels of ``tile``: the model's, masts completed up their column."""
    indices, probs = seg.predict_tile(tile)
    return complete_masts(tile.local_xyz(), probs, indices, Settings().net.columns)


def row(name: str, iou: np.ndarray) -> str:
    rw = list(RAILWAY_INDICES)
    return f"| {name} | " + " | ".join(f"{v:.3f}" for v in iou) + f" | {iou[rw].mean():.3f} |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ckpt", nargs="+", default=[], help="NAME=CHECKPOINT (or NAME=MODEL.onnx)")
    ap.add_argument("--tiles", type=Path, nargs="+", required=True, help="held-out folders")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--name", default="eval_net")
    a = ap.parse_args()
    head = "| | " + " | ".join(NAMES) + " | mIoU (railway) |\n|" + "---|" * (len(NAMES) + 2)
    lines = [f"# {a.name}", "", f"`python -m bench.quality.net {' '.join(sys.argv[1:])}`", ""]
    with tempfile.TemporaryDirectory() as tmp:
        models = {}
        for spec in a.ckpt:
            name, _, path = spec.partition("=")
            p = Path(path)
            onnx = p if p.suffix == ".onnx" else export_ckpt(p, Path(tmp) / f"{name}.onnx")
            models[name] = OnnxSegmenter(onnx, threads=a.threads, preset="als")
        for folder in a.tiles:
            lines += [
                f"## {folder.name}",
                "",
                head,
                row("classical robust", pooled(folder, classical_label)),
            ]
            for name, seg in models.items():
                lines.append(row(name, pooled(folder, lambda t, s=seg: network_label(s, t))))
            lines.append("")
            print("\n".join(lines[-len(models) - 4 :]), flush=True)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{a.name}.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
