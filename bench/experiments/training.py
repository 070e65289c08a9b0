"""A short real training run of a network preset, its learning curve and held-out IoU.

1. Training data: ``python train.py prepare`` into ``--data`` unless it is there (train seed
   7100, validation seed 7200 by default: ``train.py``).
2. ``python train.py fit --config CONFIG`` in this process, capped at ``--minutes``.
3. The best checkpoint (by ``val/miou``) scored on held-out tiles from ``--test-seed`` (never
   used for anything else), every point once, beside the classical robust pipeline on the
   same tiles.
4. ``bench/results/<name>.png`` (validation IoU against training minutes, training loss
   against steps) and ``bench/results/<name>.md`` (the table and the commands).

    python -m bench.experiments.training --config configs/net_als.yaml --minutes 10
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch
from torchmetrics.classification import MulticlassJaccardIndex

import train as train_cli
from bench.paths import RESULTS
from railseg.classes import NAMES, NUM_CLASSES, RAILWAY_INDICES
from railseg.classical import classify
from railseg.classical.config import ClassicalConfig
from railseg.net.data import RailDataModule
from railseg.net.module import RailSegModule
from railseg.net.sources import list_tiles, read_als, read_als_truth


def classical_iou(folder: Path) -> np.ndarray:
    """Pooled per-class IoU of the classical robust pipeline over every point."""
    metric = MulticlassJaccardIndex(num_classes=NUM_CLASSES, average="none", ignore_index=255)
    for path in list_tiles(folder, truth=True):
        cloud, codes = read_als(path)
        pred, _ = classify(cloud.xyz, codes, ClassicalConfig())
        truth = read_als_truth(path).labels
        metric.update(
            torch.from_numpy(pred.astype(np.int64)), torch.from_numpy(truth.astype(np.int64))
        )
    return metric.compute().numpy()


def plot(csv_path: Path, png: Path, title: str) -> None:
    """Validation IoU per class and mIoU against minutes; training loss against steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(csv.DictReader(csv_path.open()))
    val = [r for r in rows if r.get("val/miou")]
    loss = [(int(r["step"]), float(r["train/loss_step"])) for r in rows if r.get("train/loss_step")]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    t = [float(r["val/minutes"]) for r in val]
    a.plot(t, [float(r["val/miou"]) for r in val], "k-o", lw=2, label="mIoU (railway)")
    for name in NAMES[1:]:
        a.plot(t, [float(r[f"val/iou_{name}"]) for r in val], "--", label=name)
    a.axhline(0.9, color="grey", lw=0.8)
    a.set(xlabel="training minutes (shared 2-core CPU)", ylabel="validation IoU", ylim=(0, 1))
    a.legend(fontsize=8)
    if loss:
        b.plot(*zip(*loss, strict=True), lw=0.8)
    b.set(xlabel="step", ylabel="training loss (CE + Lovász)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(png, dpi=100)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--config",
        action="append",
        help="a train.py config; repeat to layer (default configs/net_als.yaml)",
    )
    ap.add_argument("--data", type=Path, default=Path("bench/data/net_als"))
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--test-seed", type=int, default=7300)
    ap.add_argument("--test-tiles", type=int, default=3)
    ap.add_argument("--name", default="train_als")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (1: see the report)")
    a, extra = ap.parse_known_args()  # the rest goes to ``train.py fit`` (e.g. --data.seed 1)
    a.config = a.config or ["configs/net_als.yaml"]
    torch.set_num_threads(a.threads)
    if not (a.data / "train").is_dir():
        subprocess.run([sys.executable, "train.py", "prepare", "--out", str(a.data)], check=True)
    test = a.data.parent / f"{a.data.name}_test_{a.test_seed}"
    if not test.is_dir():
        cmd = [sys.executable, "-m", "synthetic", "als", str(test), "--tiles", str(a.test_tiles)]
        cmd += ["--seed", str(a.test_seed), "--size", "100", "--no-progress"]
        subprocess.run(cmd, check=True)
    m = int(a.minutes)
    limit = f"00:00:{m:02d}:{int(round((a.minutes - m) * 60)):02d}"
    t0 = time.perf_counter()
    configs = [arg for c in a.config for arg in ("--config", c)]
    folders = ["--data.train_truth", f"[{a.data / 'train'}]"]
    folders += ["--data.val_truth", f"[{a.data / 'val'}]"]
    cli = train_cli.main(["fit", *configs, "--trainer.max_time", limit, *folders, *extra])
    fit_s = time.perf_counter() - t0
    trainer = cli.trainer
    best = trainer.checkpoint_callback.best_model_path
    log_dir = Path(trainer.log_dir)
    RESULTS.mkdir(exist_ok=True)
    png = RESULTS / f"{a.name}.png"
    plot(
        log_dir / "metrics.csv",
        png,
        f"{' + '.join(a.config)}: {trainer.current_epoch} epochs, {fit_s / 60:.1f} min",
    )
    model = RailSegModule.load_from_checkpoint(best)
    dm = RailDataModule(preset=model.hparams.preset, val_truth=[str(test)])
    res = trainer.validate(model, datamodule=dm, verbose=False)[0]
    net = np.array([res[f"val/iou_{n}"] for n in NAMES])
    cls = classical_iou(test)
    rw = list(RAILWAY_INDICES)
    head = "| | " + " | ".join(NAMES) + " | mIoU (railway) |\n|" + "---|" * (len(NAMES) + 2)
    cmd = " ".join(["python -m bench.experiments.training", *sys.argv[1:]])
    lines = [
        f"# {a.name}",
        "",
        f"`{cmd}`",
        "",
        f"- training: {fit_s / 60:.1f} min wall ({trainer.current_epoch} epochs, "
        f"{trainer.global_step} steps), run folder `{log_dir}`, best `{Path(best).name}`",
        f"- held-out test: {a.test_tiles} tiles of 100 m from seed {a.test_seed}, "
        "every point once; training tiles from `train.py prepare` defaults",
        "",
        head,
        "| net | " + " | ".join(f"{v:.3f}" for v in net) + f" | {net[rw].mean():.3f} |",
        "| classical robust | "
        + " | ".join(f"{v:.3f}" for v in cls)
        + f" | {cls[rw].mean():.3f} |",
        "",
        f"![learning curve]({png.name})",
        "",
    ]
    (RESULTS / f"{a.name}.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
