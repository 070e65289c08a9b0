"""``railseg adapt`` and ``adapt-scans``: fine-tune the ALS network on a survey's own tiles
(:mod:`railseg.net.adapt`), the scan network on a trip's own scans
(:mod:`railseg.api.adapt_scans_run`).

Registered on the app by :mod:`railseg.cli`; the work is :func:`railseg.api.adapt.adapt`'s (the
Python API's ``railseg.adapt``), which checks every path before the first tile is read.
Ctrl-C stops it with exit 130 and no model written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text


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
            help="The first round's labels: auto (the base model where the rules show no sign "
            "of it being wrong, the rules elsewhere) or rules (the classical teacher alone)."
        ),
    ] = "auto",
    config: Annotated[
        Path | None, typer.Option("--config", "-c", help="YAML: the teacher's settings.")
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar over the rounds.")] = True,
) -> None:
    """Fine-tune the ALS network on your own tiles. Example: railseg adapt tiles/ my.onnx"""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from railseg.api.adapt import adapt as run

    console = Console(stderr=True, highlight=False)
    columns = (TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn())
    with Progress(*columns, console=console, disable=not progress, transient=True) as bar:
        task = bar.add_task("adapt", total=1.0)

        def say(what: str, frac: float) -> None:
            bar.update(task, description=what, completed=frac)

        card = run(tiles, out, minutes, seed, base, rounds, steps, teacher, config, say)
    table = Table(title=Text(f"railseg adapt → {out}"), show_header=False)
    table.add_row("tiles / points", f"{len(card.tiles)} / {card.points:,}")
    table.add_row("minutes", f"{card.minutes:.1f} of {minutes:g}")
    table.add_row("rounds / steps", f"{card.rounds} / {', '.join(map(str, card.steps))}")
    for name, v in card.agreement.items():
        table.add_row(f"agreement: {name}", "-" if v is None else f"{v:.3f}")
    table.add_row("card", Text(str(out.with_suffix(".json"))))
    console.print(table)


def adapt_scans(
    trip: Annotated[Path, typer.Argument(help="A trip folder with map.osm and gnss.csv.")],
    out: Annotated[
        Path, typer.Argument(help="The adapted scan model (and OUT.json, OUT.verify.json).")
    ],
    minutes: Annotated[
        float, typer.Option(min=0.5, max=1440, help="Time budget, teacher and rounds included.")
    ] = 15.0,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the crops.")] = 0,
    base: Annotated[
        Path | None, typer.Option(help="Scan model to start from (default: the shipped one).")
    ] = None,
    rounds: Annotated[
        int, typer.Option(min=1, max=2, help="1: placed by GNSS; 2: then again by a replay.")
    ] = 1,
    steps: Annotated[
        int | None,
        typer.Option(min=1, help="Steps per round instead of the time budget (reproducible)."),
    ] = None,
    max_scans: Annotated[
        int, typer.Option(min=1, help="Scans the teacher labels, evenly spread.")
    ] = 400,
    radius_m: Annotated[
        float, typer.Option(min=0.5, max=50, help="A candidate this near a mapped mast is one.")
    ] = 4.0,
    config: Annotated[
        Path | None, typer.Option("--config", "-c", help="YAML: settings (net.threads).")
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar over the rounds.")] = True,
) -> None:
    """Fine-tune the scan network on a trip, taught by its map. Example: railseg adapt-scans
    trip/ trip.onnx"""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from railseg.api.adapt_scans import adapt_scans as run

    console = Console(stderr=True, highlight=False)
    columns = (TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn())
    with Progress(*columns, console=console, disable=not progress, transient=True) as bar:
        task = bar.add_task("adapt-scans", total=1.0)

        def say(what: str, frac: float) -> None:
            bar.update(task, description=what, completed=frac)

        card = run(trip, out, minutes, seed, base, rounds, steps, max_scans, radius_m, config, say)
    table = Table(title=Text(f"railseg adapt-scans → {out}"), show_header=False)
    table.add_row("scans used / trip", f"{card.scans_used} / {card.scans}")
    table.add_row("map masts", str(card.map_masts))
    table.add_row("minutes", f"{card.minutes:.1f} of {minutes:g}")
    table.add_row("rounds / steps", f"{card.rounds} / {', '.join(map(str, card.steps))}")
    for place, c in zip(card.placement, card.candidates, strict=True):
        row = f"{c['positive']} / {c['negative']} / {c['unsure']} of {c['candidates']}"
        table.add_row(f"masts / not / unsure ({place})", row)
    v = card.verifier
    table.add_row(
        "pole verifier",
        f"refitted on {v['positives']} / {v['negatives']}" if v["refitted"] else "the base's",
    )
    table.add_row("card", Text(str(out.with_suffix(".json"))))
    console.print(table)


def register(app: typer.Typer) -> None:
    """Add ``adapt`` and ``adapt-scans`` to the ``railseg`` app."""
    app.command("adapt")(adapt)
    app.command("adapt-scans")(adapt_scans)
