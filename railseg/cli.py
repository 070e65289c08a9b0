"""The ``railseg`` command line (typer + rich).

Every command reports bad input as one line on stderr and exit code 2; SIGINT and SIGTERM
stop it with exit 130 and 143 and a line saying what was finished. Paths are printed
literally (never read as rich markup).
"""

from __future__ import annotations

import signal
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from railseg import __version__
from railseg.cli_survey import metres as _metres
from railseg.errors import (
    Interrupted,
    RailsegError,
    Stopped,
    last_signal,
    os_problem,
    record_signals_only,
    signals_interrupt,
)
from railseg.segment_tile import Method, Variant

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


def _buffer_range(value: float | None) -> float | None:
    """--buffer: metres from 0 to 500 (a NaN says so, not that it is over 500)."""
    if value is not None and not 0.0 <= value <= 500.0:
        raise typer.BadParameter(f"must be a number of metres from 0 to 500 (got {value:g})")
    return value


@app.command()
def segment(
    input: Annotated[Path, typer.Argument(help="LAS/LAZ tile, or a directory of tiles.")],
    output: Annotated[  # a str: the trailing "/" of "make this directory" must survive
        str, typer.Argument(help="Output file, or directory (a directory run, or ending in /).")
    ],
    method: Annotated[
        Method,
        typer.Option(
            help="Segmenter: the rules (classical), the network (net), or the network where "
            "it agrees with the rules and the rules where it does not (auto)."
        ),
    ] = Method.classical,
    variant: Annotated[
        Variant | None, typer.Option(help="Classical variant (default from the config: robust).")
    ] = None,
    config: Annotated[Path | None, _CONFIG] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar over tiles.")] = True,
    buffer: Annotated[
        float | None,
        typer.Option(
            callback=_buffer_range,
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
            help="ONNX model for --method net or auto (default: the shipped als.onnx).",
            rich_help_panel="Network",
        ),
    ] = None,
    threads: Annotated[
        int | None,
        typer.Option(
            min=1,
            max=256,
            help="onnxruntime threads per process (default net.threads; unset: the cores, "
            "shared among the workers).",
            rich_help_panel="Network",
        ),
    ] = None,
) -> None:
    """Label rails, wires and masts. Example: railseg segment tiles/ out/ --workers 2"""
    from railseg.survey.run import SegmentRequest, run_cli

    run_cli(
        SegmentRequest(
            input=input,
            output=output,
            method=method,
            variant=variant,
            config=config,
            progress=progress,
            buffer=buffer,
            force=force,
            workers=workers,
            scheduler=scheduler,
            model=model,
            threads=threads,
        )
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


def _register() -> None:
    from railseg import cli_adapt, cli_survey, cli_trips

    cli_survey.register(app)
    cli_trips.register(app)
    cli_adapt.register(app)


_register()


def _say(label: str, style: str, message: object) -> None:
    console.print(Text(f"{label}: ", style) + Text(str(message)), soft_wrap=True)


def main(argv: list[str] | None = None, restore_signals: bool = True) -> None:
    """Entry point: user errors become one line on stderr and exit code 2; a signal, one line
    saying what was written and exit 130 or 143.

    Once the command has ended, a signal no longer cuts what is being said: it is recorded,
    and a run that finished although a signal came (one swallowed on its way) says so and
    exits with the signal's code. ``restore_signals=False`` (the console script) keeps it so
    to the process's end.
    """
    import os

    os.environ["RUST_BACKTRACE"] = "0"  # a LAZ decoder panic on a corrupt file: no Rust trace
    with signals_interrupt(restore=restore_signals):
        try:
            try:
                code, line = _outcome(argv)
            finally:
                record_signals_only()
        except Interrupted as exc:  # came as the command ended, before its outcome was taken
            why = f"{exc} as the command ended: {_UNSURE}"
            code, line = exc.exit_code, ("interrupted", "yellow", why)
        if not code and last_signal:  # finished, but a signal came and was swallowed
            name = signal.Signals(last_signal[0]).name
            code = 128 + last_signal[0]
            why = f"{name} came as the command finished; its outputs are complete"
            line = ("interrupted", "yellow", why)
        if line is not None:
            _say(*line)
    if code:
        sys.exit(code)


#: what an interrupt outside a command's own accounting can say truthfully
_UNSURE = "each file the command writes is renamed into place whole: complete or absent"


def _outcome(argv: list[str] | None) -> tuple[int, tuple[str, str, str] | None]:
    """Run the app: (exit code, the line to say or None)."""
    try:
        code = app(args=argv, standalone_mode=False)
    except Stopped as exc:
        return exc.exit_code, ("interrupted", "yellow", str(exc))
    except RailsegError as exc:
        return exc.exit_code, ("error", "red", str(exc))
    except typer.Exit as exc:
        return exc.exit_code, None
    except typer.Abort:
        return 130, ("interrupted", "yellow", "aborted")
    except MemoryError:
        return 2, ("error", "red", "out of memory")
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return 2, ("error", "red", f"{where}{os_problem(exc)}")
    except Exception as exc:  # click usage errors arrive here in non-standalone mode
        if hasattr(exc, "format_message") and hasattr(exc, "exit_code"):
            ctx = getattr(exc, "ctx", None)
            where = f" (see: {ctx.command_path} --help)" if ctx is not None else ""
            return exc.exit_code or 2, ("error", "red", f"{exc.format_message()}{where}")
        raise
    if code == 130:  # typer turns an interrupt its command did not account for into 130
        signum = last_signal[0] if last_signal else 2
        last_signal.clear()  # said here; not a swallowed one
        name = signal.Signals(signum).name
        return 128 + signum, ("interrupted", "yellow", f"interrupted by {name}: stopped; {_UNSURE}")
    if code:  # typer returns an exit code instead of raising (e.g. a command's typer.Exit)
        return code, None
    return 0, None


def entry() -> None:
    """The console script ``railseg``: :func:`main` keeping its signal handlers to the end,
    then SIGINT and SIGTERM ignored while the interpreter shuts down (its finalization resets
    Python handlers to the default, so a late signal would kill the finished process, rc -2,
    with no line; the command's line has been said and its outputs are complete)."""
    try:
        main(restore_signals=False)
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
