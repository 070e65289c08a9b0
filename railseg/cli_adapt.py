"""``railseg adapt``: fine-tune the ALS network on a survey's own tiles (:mod:`railseg.net.adapt`).

Registered on the app by :mod:`railseg.cli`. Every path is checked before the first tile is
read: the input (a LAS/LAZ file or a folder of them), ``--base`` (an ALS model), and the
output (its folder exists and is writable; it is not an input). Ctrl-C stops it with exit 130
and no model written.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from railseg.errors import InputError, OutputError


def tiles_of(path: Path) -> list[Path]:
    """The LAS/LAZ tiles of a file or folder (a folder's truth copies left out as
    :func:`railseg.net.sources.list_tiles` does); an error when there are none."""
    from railseg.net.sources import list_tiles

    if path.is_file():
        if path.suffix.lower() not in (".las", ".laz"):
            raise InputError(path, "not a LAS/LAZ file")
        return [path]
    if not path.exists():
        raise InputError(path, "no such file or folder")
    tiles = list_tiles(path, truth=False)
    if not tiles:
        raise InputError(path, "the folder holds no LAS/LAZ tiles")
    return tiles


def check_output(out: Path, inputs: list[Path]) -> None:
    """``out`` can be written (its folder exists and is writable) and is not an input."""
    from railseg.io.atomic_dir import check_outside

    check_outside(out, inputs, "model")
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"{out}: the folder {folder} does not exist")
    if out.is_dir():
        raise OutputError(f"{out}: is a folder; name the .onnx file to write")
    if not os.access(folder, os.W_OK):
        raise OutputError(f"{out}: the folder {folder} is not writable")


def adapt(
    tiles: Annotated[Path, typer.Argument(help="A LAS/LAZ tile or a folder of them (unlabelled).")],
    out: Annotated[Path, typer.Argument(help="The adapted ONNX model to write (and OUT.json).")],
    minutes: Annotated[
        float, typer.Option(min=0.5, max=1440, help="Time budget, teacher and rounds included.")
    ] = 15.0,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the crops.")] = 0,
    base: Annotated[
        Path | None, typer.Option(help="ALS model to start from (default: the shipped als.onnx).")
    ] = None,
    rounds: Annotated[int, typer.Option(min=1, max=20, help="Self-training rounds.")] = 3,
    steps: Annotated[
        int | None,
        typer.Option(min=1, help="Steps per round instead of the time budget (reproducible)."),
    ] = None,
    teacher: Annotated[
        str,
        typer.Option(
            help="The first round's labels: rules (the classical teacher) or auto (the base "
            "model where the rules show no sign of it being wrong)."
        ),
    ] = "rules",
    config: Annotated[
        Path | None, typer.Option("--config", "-c", help="YAML: the teacher's settings.")
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar over the rounds.")] = True,
) -> None:
    """Fine-tune the ALS network on your own tiles. Example: railseg adapt tiles/ my.onnx"""
    import torch
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from railseg.config import load_settings
    from railseg.net.adapt import AdaptOptions
    from railseg.net.adapt import adapt as run
    from railseg.threads import onnx_threads

    if teacher not in ("rules", "auto"):
        raise InputError(teacher, "unknown --teacher; use rules or auto")
    paths = tiles_of(tiles)
    opts = AdaptOptions(minutes=minutes, seed=seed, rounds=rounds, steps=steps, teacher=teacher)
    if base is not None:
        if not base.is_file():
            raise InputError(base, "model file not found (--base)")
        opts.base = base
    check_output(out, [*paths, opts.base])
    settings = load_settings(config)
    opts.threads = onnx_threads(settings.net.threads)
    torch.set_num_threads(opts.threads)
    console = Console(stderr=True, highlight=False)
    columns = (TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn())
    with Progress(*columns, console=console, disable=not progress, transient=True) as bar:
        task = bar.add_task("adapt", total=1.0)

        def say(what: str, frac: float) -> None:
            bar.update(task, description=what, completed=frac)

        card = run(paths, out, settings.classical, opts, say)
    table = Table(title=Text(f"railseg adapt → {out}"), show_header=False)
    table.add_row("tiles / points", f"{len(card.tiles)} / {card.points:,}")
    table.add_row("minutes", f"{card.minutes:.1f} of {minutes:g}")
    table.add_row("rounds / steps", f"{card.rounds} / {', '.join(map(str, card.steps))}")
    for name, v in card.agreement.items():
        table.add_row(f"agreement: {name}", "-" if v is None else f"{v:.3f}")
    table.add_row("card", Text(str(out.with_suffix(".json"))))
    console.print(table)


def register(app: typer.Typer) -> None:
    """Add ``adapt`` to the ``railseg`` app."""
    app.command("adapt")(adapt)
