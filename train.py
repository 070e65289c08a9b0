"""Train the railseg segmentation network on CPU (LightningCLI).

    python train.py prepare --out bench/data/net_als            # synthetic training data
    python train.py fit --config configs/net_als.yaml           # train
    python train.py fit --config configs/net_als.yaml --trainer.max_epochs 2
    python train.py validate --config configs/net_als.yaml --ckpt_path runs/.../best.ckpt

``fit`` saves, per run, under ``trainer.logger.save_dir/.../version_N/``: ``config.yaml``
(LightningCLI's SaveConfigCallback: the config as run), ``metrics.csv`` (CSVLogger) and
``checkpoints/`` (best by ``val/miou`` and ``last.ckpt``). ``model.preset`` sets the data
module's preset too (linked). Before training starts, ``fit`` checks every data folder set
(a folder without tiles or scans is one line naming it, exit 2) and that validation data is
there when a callback (``EarlyStopping``) needs ``val/`` metrics. A ``fit`` that fails leaves no
new ``version_N/``: the folder it made is removed, unless it already holds checkpoints, which
are kept and named in one line (so too after Ctrl-C, exit 130).

``prepare`` writes synthetic data with the generator's own CLI (``python -m synthetic
als|trip``, one subprocess per folder): ``train/`` and ``val/`` from different seeds. Into a
folder that already holds a prepared set (``train/`` or ``val/`` not empty) it refuses (one
line, exit 2, nothing deleted) unless given ``--overwrite``, which replaces the generator's
files there::

    python train.py prepare --out bench/data/net_als --overwrite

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
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

from lightning.pytorch.callbacks import EarlyStopping, ModelCheckpoint
from lightning.pytorch.cli import LightningCLI
from lightning.pytorch.utilities import rank_zero_only

from railseg.errors import Interrupted, OutputError, RailsegError, Stopped
from railseg.net.data import RailDataModule
from railseg.net.module import RailSegModule


def _global_zero() -> bool:
    """Whether this is the process of global rank 0 (known from the environment before the
    trainer has set up its processes: ``RANK``, ``LOCAL_RANK``, ``SLURM_PROCID``, ``NODE_RANK``)."""
    return rank_zero_only.rank == 0 and os.environ.get("NODE_RANK", "0") == "0"


class RailCLI(LightningCLI):
    """LightningCLI with ``model.preset`` linked to ``data.preset``; ``fit`` checks its data
    before training and removes the run folder it made when it fails (module docstring)."""

    _run_dir: Path | None = None  # the version_N folder this fit made (rank 0 only)
    _made: tuple[Path, ...] = ()  # that folder and the parents it had to create

    def add_arguments_to_parser(self, parser: object) -> None:
        parser.link_arguments("model.preset", "data.preset")  # type: ignore[attr-defined]

    def before_fit(self) -> None:
        """Bad input is found here, before the logger makes a folder or training starts."""
        dm = self.datamodule
        if isinstance(dm, RailDataModule):
            dm.check_folders("fit")
            if not dm.val_truth:
                for cb in self.trainer.callbacks:  # type: ignore[attr-defined]
                    if isinstance(cb, EarlyStopping) and cb.strict:
                        raise RailsegError(
                            f"no validation data (data.val_truth is empty) for EarlyStopping "
                            f"on {cb.monitor}: set data.val_truth, or remove the callback"
                        )
        self._claim_run_dir()

    def _claim_run_dir(self) -> None:
        """Create the logger's ``version_N/`` now, so that it is known to be this run's."""
        logger = self.trainer.logger
        log_dir = getattr(logger, "log_dir", None) if logger is not None else None
        if log_dir is None or not _global_zero():
            return
        run = Path(log_dir)
        missing = [d for d in (run, *run.parents) if not d.exists()]
        try:
            run.mkdir(parents=True)
        except FileExistsError:
            return  # an earlier run's folder (a version set by hand): never removed
        except OSError as exc:
            raise OutputError(f"{run}: cannot create the run folder: {exc}") from None
        self._run_dir, self._made = run, tuple(missing)

    def _run_subcommand(self, subcommand: str) -> None:
        if subcommand != "fit":
            super()._run_subcommand(subcommand)
            return
        main = threading.current_thread() is threading.main_thread()
        sigint = signal.getsignal(signal.SIGINT) if main else None
        try:
            super()._run_subcommand(subcommand)
        except BaseException as exc:
            self._after_failed_fit(exc)
            raise
        finally:
            if main:  # Lightning ignores SIGINT from a Ctrl-C on; not beyond the fit
                signal.signal(signal.SIGINT, sigint)

    def _checkpoints(self) -> list[Path]:
        """The checkpoint files this fit saved (that are still there)."""
        paths: set[Path] = set()
        for cb in self.trainer.checkpoint_callbacks:  # type: ignore[attr-defined]
            if isinstance(cb, ModelCheckpoint):
                names = [cb.best_model_path, cb.last_model_path, *cb.best_k_models]
                paths |= {Path(n) for n in names if n and Path(n).is_file()}
        return sorted(paths)

    def _after_failed_fit(self, exc: BaseException) -> None:
        """Keep the run folder when it holds checkpoints (and say so), else remove it if this
        fit made it; a Ctrl-C becomes :class:`~railseg.errors.Stopped` (exit 130)."""
        # Lightning turns a Ctrl-C inside the trainer into sys.exit(1)
        interrupted = isinstance(exc, KeyboardInterrupt) or (
            isinstance(exc, SystemExit) and self.trainer.interrupted
        )
        ckpts = self._checkpoints() if _global_zero() else []
        run = self._run_dir
        if run is not None and not any(p.is_relative_to(run) for p in ckpts):
            self._remove_run_dir()  # checkpoints elsewhere (a dirpath set) are kept there
            removed = f", {run} removed"
        else:
            removed = ""
        if ckpts:
            where = run if run is not None and not removed else ckpts[0].parent
            shown = ", ".join(
                str(p.relative_to(where) if p.is_relative_to(where) else p) for p in ckpts
            )
            summary = f"kept {where} with {len(ckpts)} checkpoint(s): {shown}{removed}"
        else:
            summary = "no checkpoint saved" + removed
        if interrupted:
            raise Stopped(Interrupted(signal.SIGINT), summary) from None
        if ckpts:
            print(f"fit failed: {summary}", file=sys.stderr, flush=True)

    def _remove_run_dir(self) -> None:
        if self._run_dir is None:
            return
        shutil.rmtree(self._run_dir, ignore_errors=True)
        for parent in self._made[1:]:  # the parents it created, when nothing else is there
            try:
                parent.rmdir()
            except OSError:
                break


def prepare_commands(
    out: Path,
    kind: str,
    train_seed: int,
    val_seed: int,
    count: float,
    val_count: float,
    size: float,
    trips: int = 1,
    overwrite: bool = False,
    randomise: bool = False,
) -> list[list[str]]:
    """The generator command lines that ``prepare`` runs (train and val folders).

    ``als``: ``count`` tiles into ``train/``, ``val_count`` into ``val/``. ``scan``: one trip
    of ``count`` s into ``train/``, or with ``trips`` > 1 that many trips (seeds
    ``train_seed + k``, every fourth one with ``--poles few``) into ``train/trip_K/`` (the data
    module reads a folder of trips); a trip of ``val_count`` s into ``val/`` (none for 0).
    ``overwrite`` passes ``--overwrite`` (the generator then replaces its files there);
    ``randomise`` passes ``--randomise`` to the training trips (a sensor, mounting, intensity
    convention, mast designs and look-alikes drawn per trip; the validation trip is drawn too).
    """
    py = [sys.executable, "-m", "synthetic"]
    tail = ["--no-progress", *(["--overwrite"] if overwrite else [])]
    if kind == "als":
        sets = (("train", train_seed, count), ("val", val_seed, val_count))
        return [
            [*py, "als", str(out / sub), "--tiles", str(int(n)), "--seed", str(seed)]
            + ["--size", str(size), *tail]
            for sub, seed, n in sets
            if n > 0
        ]
    if trips <= 1:
        runs = [(out / "train", train_seed, count, "many")]
    else:
        runs = [
            (out / "train" / f"trip_{k}", train_seed + k, count, "few" if k % 4 == 2 else "many")
            for k in range(trips)
        ]
    runs += [(out / "val", val_seed, val_count, "many")] if val_count > 0 else []
    drawn = ["--randomise"] if randomise else []
    return [
        [*py, "trip", str(target), "--seed", str(seed), "--duration", f"{n:g}"]
        + ["--poles", poles, *drawn, *tail]
        for target, seed, n, poles in runs
    ]


def prepared_set(out: Path) -> list[str]:
    """The folders of an earlier prepared set in ``out`` (``train/``, ``val/`` not empty)."""
    found = []
    for sub in ("train", "val"):
        d = out / sub
        if d.exists() and (not d.is_dir() or any(d.iterdir())):
            found.append(f"{sub}/")
    return found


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
    ap.add_argument(
        "--randomise",
        action="store_true",
        help="scan: each trip drawn (python -m synthetic trip --randomise)",
    )
    ap.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an earlier prepared set in --out (without it, prepare refuses)",
    )
    a = ap.parse_args(argv)
    old = prepared_set(a.out)
    if old and not a.overwrite:
        raise OutputError(
            f"{a.out}: already holds a prepared set ({', '.join(old)}); choose another --out, "
            "or pass --overwrite to replace it"
        )
    cmds = prepare_commands(
        a.out,
        a.kind,
        a.train_seed,
        a.val_seed,
        a.count,
        a.val_count,
        a.size,
        a.trips,
        a.overwrite,
        a.randomise,
    )
    for cmd in cmds:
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
    """:func:`main` with bad input (data folders, files) as one line and exit code 2 (a run
    stopped by Ctrl-C: 130); ``prepare``'s exit code returned, not raised."""
    argv = sys.argv[1:] if args is None else list(args)
    try:
        if argv[:1] == ["prepare"]:
            return prepare(argv[1:])
        main(args)
    except RailsegError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    return 0


if __name__ == "__main__":
    raise SystemExit(run())
