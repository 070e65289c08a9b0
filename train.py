"""Train the railseg segmentation network on CPU (LightningCLI).

    python train.py prepare --out bench/data/net_als            # synthetic training data
    python train.py fit --config configs/net_als.yaml           # train
    python train.py fit --config configs/net_als.yaml --trainer.max_epochs 2
    python train.py validate --config configs/net_als.yaml --ckpt_path runs/.../best.ckpt

``fit`` saves, per run, under ``trainer.logger.save_dir/.../version_N/``: ``config.yaml``
(LightningCLI's SaveConfigCallback: the config as run), ``metrics.csv`` (CSVLogger) and
``checkpoints/`` (best by ``val/miou`` and ``last.ckpt``). ``model.preset`` sets the data
module's preset too (linked). ``prepare`` writes synthetic data with the generator's own CLI
(``python -m synthetic als|trip``, one subprocess per folder): ``train/`` and ``val/`` from
different seeds.

Several processes (DDP, gloo on CPU; docs/survey-scale.md)::

    python train.py fit --config configs/net_als.yaml \
        --trainer.accelerator cpu --trainer.strategy ddp --trainer.devices 2

Lightning starts ranks 1.. by running this command line again, so start DDP from the shell
(or torchrun, or srun with ``--trainer.num_nodes N``), not through :func:`main` with ``args``
from inside another program (the other ranks would run that program's command line). Each
rank draws its own disjoint share of ``data.samples_per_epoch`` crops; ``data.batch_size`` is
per process, so a step trains on ``batch_size × devices × num_nodes`` crops.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from lightning.pytorch.cli import LightningCLI

from railseg.errors import RailsegError
from railseg.net.data import RailDataModule
from railseg.net.module import RailSegModule


class RailCLI(LightningCLI):
    """LightningCLI with ``model.preset`` linked to ``data.preset``."""

    def add_arguments_to_parser(self, parser: object) -> None:
        parser.link_arguments("model.preset", "data.preset")  # type: ignore[attr-defined]


def prepare_commands(
    out: Path,
    kind: str,
    train_seed: int,
    val_seed: int,
    count: float,
    val_count: float,
    size: float,
    trips: int = 1,
) -> list[list[str]]:
    """The generator command lines that ``prepare`` runs (train and val folders).

    ``als``: ``count`` tiles into ``train/``, ``val_count`` into ``val/``. ``scan``: one trip
    of ``count`` s into ``train/``, or with ``trips`` > 1 that many trips (seeds
    ``train_seed + k``, every fourth one with ``--poles few``) into ``train/trip_K/`` (the data
    module reads a folder of trips); a trip of ``val_count`` s into ``val/`` (none for 0).
    """
    py = [sys.executable, "-m", "synthetic"]
    if kind == "als":
        sets = (("train", train_seed, count), ("val", val_seed, val_count))
        return [[*py, "als", str(out / sub), "--tiles", str(int(n)), "--seed", str(seed),
                 "--size", str(size), "--no-progress", "--overwrite"]
                for sub, seed, n in sets if n > 0]  # fmt: skip
    runs = [(out / "train", train_seed, count, "many")] if trips <= 1 else [
        (out / "train" / f"trip_{k}", train_seed + k, count, "few" if k % 4 == 2 else "many")
        for k in range(trips)]  # fmt: skip
    runs += [(out / "val", val_seed, val_count, "many")] if val_count > 0 else []
    return [[*py, "trip", str(target), "--seed", str(seed), "--duration", f"{n:g}", "--poles",
             poles, "--no-progress", "--overwrite"] for target, seed, n, poles in runs]  # fmt: skip


def prepare(argv: list[str]) -> int:
    """``python train.py prepare``: generate synthetic train/val data (see ``--help``)."""
    ap = argparse.ArgumentParser(prog="train.py prepare", description=prepare.__doc__)
    ap.add_argument("--out", type=Path, required=True, help="folder for train/ and val/")
    ap.add_argument("--kind", choices=("als", "scan"), default="als")
    ap.add_argument("--train-seed", type=int, default=7100)
    ap.add_argument("--val-seed", type=int, default=7200)
    ap.add_argument("--count", type=float, default=16, help="tiles (als) or s per trip (scan)")
    ap.add_argument("--val-count", type=float, default=3, help="0: no validation set")
    ap.add_argument("--trips", type=int, default=4, help="training trips (scan)")
    ap.add_argument("--size", type=float, default=100.0, help="tile edge in m (als)")
    a = ap.parse_args(argv)
    for cmd in prepare_commands(a.out, a.kind, a.train_seed, a.val_seed, a.count, a.val_count,
                                a.size, a.trips):  # fmt: skip
        print(" ".join(cmd[1:]), flush=True)
        rc = subprocess.run(cmd, check=False).returncode
        if rc:
            return rc
    return 0


def main(args: list[str] | None = None) -> RailCLI | None:
    """Run the CLI on ``args`` (default: the command line); the CLI object after ``fit``.
    With ``--trainer.strategy ddp`` use the command line itself (module docstring)."""
    argv = sys.argv[1:] if args is None else list(args)
    if argv[:1] == ["prepare"]:
        raise SystemExit(prepare(argv[1:]))
    return RailCLI(RailSegModule, RailDataModule, args=args, save_config_kwargs={"overwrite": True})


def run(args: list[str] | None = None) -> int:
    """:func:`main` with bad input (data folders, files) as one line and exit code 2."""
    try:
        main(args)
    except RailsegError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    return 0


if __name__ == "__main__":
    raise SystemExit(run())
