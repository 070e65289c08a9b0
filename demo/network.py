"""The demo's network stage: a short training from scratch, ONNX export, inference.

Trains ``train.py fit`` on the demo's own truth tiles for a capped time (a demo of the
pipeline, not a model to use), exports it with ``railseg export``, segments the stripped
tiles with ``--method net``, and scores both the fresh model and the shipped default model
(``railseg/models/als.onnx``, trained by this repository's ``train.py``; see its model card)
beside the classical pipeline.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def train_short(als: Path, out: Path, minutes: float, seed: int) -> Path:
    """Train the ``als`` preset for at most ``minutes`` on the tiles in ``als``; the ONNX path."""
    runs = out / "runs"
    epochs = epochs_for(minutes)  # validation once, at the end: it costs as much as an epoch
    args = [
        sys.executable,
        str(ROOT / "train.py"),
        "fit",
        "--config",
        str(ROOT / "configs" / "net_als.yaml"),
        "--seed_everything",
        str(seed),
        "--trainer.max_time",
        _hms(minutes),
        "--trainer.max_epochs",
        str(epochs),
        "--trainer.check_val_every_n_epoch",
        str(epochs),
        "--trainer.enable_progress_bar",
        "false",
        "--trainer.logger.init_args.save_dir",
        str(runs),
        "--data.train_truth",
        f"[{als}]",
        "--data.val_truth",
        f"[{als}]",
        "--data.samples_per_epoch",
        "32",
        "--data.augment.max_points",
        "20000",
    ]
    subprocess.run(args, check=True, cwd=ROOT)
    ckpt = max((runs / "net_als").glob("version_*/checkpoints/last.ckpt"), key=_mtime)
    onnx = out / "demo_als.onnx"
    subprocess.run([sys.executable, "-m", "railseg", "export", str(ckpt), str(onnx)], check=True)
    return onnx


def epochs_for(minutes: float) -> int:
    """Epochs of 32 crops of 20k points that fit ``minutes`` on a quiet 2-core machine (about
    15 s each), so that the one-cycle schedule warms up and anneals inside the time cap rather
    than being cut at its peak."""
    return max(2, round(minutes * 4))


def _mtime(p: Path) -> float:
    return p.stat().st_mtime


def _hms(minutes: float) -> str:
    s = max(int(minutes * 60), 1)
    return f"00:{s // 3600:02d}:{s % 3600 // 60:02d}:{s % 60:02d}"


def segment_net(inputs: list[Path], out: Path, model: Path) -> None:
    """``railseg segment --method net`` of each input into ``out``."""
    from railseg.config import Settings
    from railseg.segment_tile import segment_file

    settings = Settings()
    settings.net.model = model
    out.mkdir(parents=True, exist_ok=True)
    for src in inputs:
        segment_file(src, out / src.name, settings, "net")


def shipped_model() -> Path | None:
    path = ROOT / "railseg" / "models" / "als.onnx"
    return path if path.is_file() else None


def pooled(pred: Path, truth: Path) -> np.ndarray:
    from railseg.evaluate import evaluate_pairs, pair_files

    return evaluate_pairs(pair_files(pred, truth)).pooled
