"""The ``railseg`` command line (typer + rich).

Every command reports bad input as one line on stderr and exit code 2; SIGINT and SIGTERM
stop it with exit 130 and 143 and a line saying what was finished. Paths are printed
literally (never read as rich markup).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from railseg import __version__
from railseg.errors import RailsegError, Stopped, last_signal, os_problem, signals_interrupt
from railseg.segment import Method, Variant

app = typer.Typer(
    name="railseg",
    help="Railway LiDAR: rails, contact wires, catenary wires and masts; pole-based localization.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
console = Console(stderr=True, highlight=False)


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


def _metres(values: object) -> str:
    return "  ".join(f"{float(v):.3f}" for v in values)


@app.command()
def info(
    path: Annotated[Path, typer.Argument(help="LAS/LAZ file to describe.")],
) -> None:
    """Check a LAS/LAZ file fully and print its summary. Example: railseg info tile.laz"""
    import numpy as np

    from railseg.io.las import read_tile

    tile = read_tile(path, keep_records=False)  # checked fully; the records are not needed
    h = tile.header
    table = Table(title=Text(str(path)), show_header=False)
    table.add_row("points", f"{len(tile):,}")
    table.add_row("version / format", f"{h.version} / {h.point_format.id}")
    table.add_row("bounds min (m)", _metres(h.mins))
    table.add_row("bounds max (m)", _metres(h.maxs))
    codes, counts = np.unique(tile.classification, return_counts=True)
    table.add_row("classes", ", ".join(f"{c}:{n}" for c, n in zip(codes, counts, strict=True)))
    Console(highlight=False).print(table)


_CONFIG = typer.Option(
    "--config", "-c", help="YAML overriding the defaults. Example: -c configs/classical.yaml"
)


@app.command("dump-config")
def dump_config(config: Annotated[Path | None, _CONFIG] = None) -> None:
    """Print the effective settings as YAML. Example: railseg dump-config -c my.yaml"""
    from railseg.config import dump_settings, load_settings

    print(dump_settings(load_settings(config)), end="")


@app.command()
def segment(
    input: Annotated[Path, typer.Argument(help="LAS/LAZ tile, or a directory of tiles.")],
    output: Annotated[  # a str: the trailing "/" of "make this directory" must survive
        str, typer.Argument(help="Output file, or directory (a directory run, or ending in /).")
    ],
    method: Annotated[Method, typer.Option(help="Segmenter.")] = Method.classical,
    variant: Annotated[
        Variant | None, typer.Option(help="Classical variant (default from the config: robust).")
    ] = None,
    config: Annotated[Path | None, _CONFIG] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar over tiles.")] = True,
    buffer: Annotated[
        float | None,
        typer.Option(
            min=0,
            max=500,
            help="m of neighbouring tiles read as context (default run.buffer: 20).",
            rich_help_panel="Survey runs",
        ),
    ] = None,
    force: Annotated[
        bool,
        typer.Option(
            help="Redo tiles the manifest says are up to date.", rich_help_panel="Survey runs"
        ),
    ] = False,
    workers: Annotated[
        int,
        typer.Option(
            min=0,
            max=256,
            help="Local pool of N worker processes (0: in this process).",
            rich_help_panel="Survey runs",
        ),
    ] = 0,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="Dask: 'local' for a LocalCluster of --workers processes, or the address of a "
            "running scheduler, e.g. tcp://host:8786.",
            rich_help_panel="Survey runs",
        ),
    ] = None,
    model: Annotated[
        Path | None,
        typer.Option(
            help="ONNX model for --method net (default: the shipped als.onnx).",
            rich_help_panel="Network",
        ),
    ] = None,
    threads: Annotated[
        int | None,
        typer.Option(
            min=1,
            max=256,
            help="onnxruntime threads (default net.threads: 2).",
            rich_help_panel="Network",
        ),
    ] = None,
) -> None:
    """Label rails, wires and masts. Example: railseg segment tiles/ out/ --workers 2"""
    from railseg.run import run_cli

    run_cli(
        input,
        output,
        method,
        variant,
        config,
        progress,
        buffer,
        force,
        workers,
        scheduler,
        model,
        threads,
    )


@app.command()
def evaluate(
    pred: Annotated[Path, typer.Argument(help="Predicted LAS/LAZ file or directory.")],
    truth: Annotated[Path, typer.Argument(help="Truth file or directory (code 0 = ignore).")],
    markdown: Annotated[
        Path | None, typer.Option(help="Also write the table as markdown here.")
    ] = None,
    allow_missing: Annotated[
        bool, typer.Option(help="Score the pairs found; count tiles without a partner.")
    ] = False,
) -> None:
    """Per-class IoU per tile and pooled. Example: railseg evaluate out/ tiles/"""
    from railseg.evaluate import render_table, report

    ev = report(pred, truth, markdown, allow_missing)
    Console(highlight=False).print(render_table(ev, f"IoU: {pred} vs {truth}"))


@app.command()
def catalog(
    root: Annotated[
        Path, typer.Argument(help="Folder of LAS/LAZ/COPC tiles (searched recursively).")
    ],
    index: Annotated[
        Path | None,
        typer.Option(help="GeoJSON of the tile footprints (default: ROOT_catalog.geojson here)."),
    ] = None,
) -> None:
    """Index a folder of tiles from their headers. Example: railseg catalog survey/"""
    from railseg.catalog import index as build
    from railseg.catalog import write_index

    cat = build(root)
    out = write_index(cat, index or Path(f"{root.resolve().name}_catalog.geojson"))
    lo = [min(t.mins[k] for t in cat.tiles) for k in range(3)]
    hi = [max(t.maxs[k] for t in cat.tiles) for k in range(3)]
    table = Table(title=Text(f"catalogue of {root}"), show_header=False)
    table.add_row("tiles", f"{len(cat.tiles):,}")
    table.add_row("points", f"{cat.points:,}")
    table.add_row("CRS", f"EPSG:{cat.epsg}" if cat.epsg else "none named in the files")
    table.add_row("bounds min (m)", _metres(lo))
    table.add_row("bounds max (m)", _metres(hi))
    for a, b in cat.duplicates():
        table.add_row("duplicate", Text(f"{a.path.name} = {b.path.name}"))
    for _, why in cat.skipped:
        table.add_row("skipped", Text(why))
    table.add_row("index", Text(str(out)))
    Console(highlight=False).print(table)


def _register() -> None:
    from railseg import cli_trips

    cli_trips.register(app)


_register()


def _say(label: str, style: str, message: object) -> None:
    console.print(Text(f"{label}: ", style) + Text(str(message)), soft_wrap=True)


def main(argv: list[str] | None = None) -> None:
    """Entry point: user errors become one line on stderr and exit code 2."""
    import os

    os.environ["RUST_BACKTRACE"] = "0"  # a LAZ decoder panic on a corrupt file: no Rust trace
    try:
        with signals_interrupt():
            code = app(args=argv, standalone_mode=False)
    except Stopped as exc:
        _say("interrupted", "yellow", exc)
        sys.exit(exc.exit_code)
    except RailsegError as exc:
        _say("error", "red", exc)
        sys.exit(exc.exit_code)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.Abort:
        _say("interrupted", "yellow", "aborted")
        sys.exit(130)
    except MemoryError:
        _say("error", "red", "out of memory")
        sys.exit(2)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        _say("error", "red", f"{where}{os_problem(exc)}")
        sys.exit(2)
    except Exception as exc:  # click usage errors arrive here in non-standalone mode
        if hasattr(exc, "format_message") and hasattr(exc, "exit_code"):
            ctx = getattr(exc, "ctx", None)
            where = f" (see: {ctx.command_path} --help)" if ctx is not None else ""
            _say("error", "red", f"{exc.format_message()}{where}")
            sys.exit(exc.exit_code or 2)
        raise
    if code == 130:  # typer turns an interrupt outside a run into a returned 130
        signum = last_signal[0] if last_signal else 2
        _say("interrupted", "yellow", "stopped before anything was written")
        sys.exit(128 + signum)
    if code:  # typer returns an exit code instead of raising (e.g. a command's typer.Exit)
        sys.exit(code)
