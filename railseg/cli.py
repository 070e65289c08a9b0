"""The ``railseg`` command line (typer + rich)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from railseg import __version__
from railseg.errors import RailsegError

app = typer.Typer(
    name="railseg",
    help="Railway LiDAR: rails, contact wires, catenary wires and masts; pole-based localization.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console(stderr=True)


def _version(value: bool) -> None:
    if value:
        print(f"railseg {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """railseg command line. Example: railseg info tile.laz"""


@app.command()
def info(
    path: Annotated[Path, typer.Argument(help="LAS/LAZ file to describe.")],
) -> None:
    """Check a LAS/LAZ file fully and print its summary. Example: railseg info tile.laz"""
    import numpy as np

    from railseg.io.las import read_tile

    tile = read_tile(path)
    h = tile.header
    table = Table(title=str(path), show_header=False)
    table.add_row("points", f"{len(tile):,}")
    table.add_row("version / format", f"{h.version} / {h.point_format.id}")
    table.add_row("bounds min", np.array2string(np.asarray(h.mins), precision=3))
    table.add_row("bounds max", np.array2string(np.asarray(h.maxs), precision=3))
    codes, counts = np.unique(tile.classification, return_counts=True)
    table.add_row("classes", ", ".join(f"{c}:{n}" for c, n in zip(codes, counts, strict=True)))
    Console().print(table)


@app.command("dump-config")
def dump_config(
    config: Annotated[
        Path | None, typer.Option("--config", "-c", help="YAML file overriding the defaults.")
    ] = None,
) -> None:
    """Print the effective settings as YAML. Example: railseg dump-config -c configs/railseg.yaml"""
    from railseg.config import dump_settings, load_settings

    print(dump_settings(load_settings(config)), end="")


_CONFIG = typer.Option("--config", "-c", help="YAML overriding the defaults (configs/*.yaml).")


@app.command()
def segment(
    input: Annotated[Path, typer.Argument(help="LAS/LAZ tile, or a directory of tiles.")],
    output: Annotated[Path, typer.Argument(help="Output file, or directory for a directory run.")],
    method: Annotated[str, typer.Option(help="Segmenter: classical.")] = "classical",
    variant: Annotated[
        str | None, typer.Option(help="Classical variant: robust (default) or seed.")
    ] = None,
    config: Annotated[Path | None, _CONFIG] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar over tiles.")] = True,
) -> None:
    """Label rails, wires and masts. Example: railseg segment tiles/ out/ --variant seed"""
    from railseg.segment import run_cli

    run_cli(input, output, method, variant, config, progress)


@app.command()
def evaluate(
    pred: Annotated[Path, typer.Argument(help="Predicted LAS/LAZ file or directory.")],
    truth: Annotated[Path, typer.Argument(help="Truth file or directory (code 0 = ignore).")],
    markdown: Annotated[
        Path | None, typer.Option(help="Also write the table as markdown here.")
    ] = None,
) -> None:
    """Per-class IoU per tile and pooled. Example: railseg evaluate out/ tiles/"""
    from railseg import classes
    from railseg.metrics import REPORTED, evaluate_pairs, pair_files
    from railseg.metrics import markdown as to_md

    ev = evaluate_pairs(pair_files(pred, truth))
    table = Table(title=f"IoU: {pred} vs {truth}")
    table.add_column("tile")
    for k in REPORTED:
        table.add_column(classes.NAMES[k], justify="right")
    fmt = lambda v: "-" if v != v else f"{v:.3f}"  # noqa: E731
    for name, iou in ev.tiles:
        table.add_row(name, *(fmt(iou[k]) for k in REPORTED))
    table.add_row("[bold]pooled[/bold]", *(fmt(ev.pooled[k]) for k in REPORTED))
    Console().print(table)
    if markdown is not None:
        markdown.write_text(to_md(ev, f"IoU: {pred} vs {truth}"))


@app.command()
def demo(
    out: Annotated[Path, typer.Option(help="Folder for every demo output.")] = Path("demo_out"),
    seed: Annotated[int, typer.Option(help="Seed of the synthetic data.")] = 7,
    tiles: Annotated[int, typer.Option(help="Number of synthetic ALS tiles.")] = 2,
) -> None:
    """Run the end-to-end demo on synthetic data. Example: railseg demo --out demo_out"""
    from railseg.demo import run

    run(out, seed=seed, tiles=tiles)


def main(argv: list[str] | None = None) -> None:
    """Entry point: user errors become one line on stderr and exit code 2."""
    import os

    os.environ["RUST_BACKTRACE"] = "0"  # a LAZ decoder panic on a corrupt file: no Rust trace
    try:
        app(args=argv, standalone_mode=False)
    except RailsegError as exc:
        console.print(f"[red]error:[/red] {exc}", highlight=False, soft_wrap=True)
        sys.exit(exc.exit_code)
    except (typer.Abort, KeyboardInterrupt):
        console.print("aborted")
        sys.exit(130)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except Exception as exc:  # click usage errors arrive here in non-standalone mode
        if hasattr(exc, "show") and hasattr(exc, "exit_code"):
            exc.show()
            sys.exit(exc.exit_code or 2)
        raise
