"""Segment a LAS/LAZ file or a directory of tiles and write the predictions.

Outputs keep the contract of ``docs/architecture.md`` (LAS 1.4, every point and dimension
kept, ``prob_<class>`` and ``entropy`` extra dims), written atomically by
:func:`railseg.io.las.write_prediction`. Every path is checked before the first tile is read
(:func:`plan`). In a directory run a bad tile is reported and the others go on; the run then
fails with exit code 2. An interrupt stops the run with a line saying what was finished.
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path

import numpy as np

from railseg import classes
from railseg.config import Settings
from railseg.errors import InputError, Interrupted, OutputError, RailsegError, Stopped, os_problem
from railseg.io.las import Tile, read_tile, write_prediction

log = logging.getLogger(__name__)
SUFFIXES = (".las", ".laz")


class Method(StrEnum):
    """How tiles are segmented."""

    classical = "classical"


class Variant(StrEnum):
    """Which classical pipeline runs."""

    robust = "robust"
    seed = "seed"


@dataclass
class Plan:
    """The (input, output) pairs of a run, checked before any tile is read."""

    pairs: list[tuple[Path, Path]]
    skipped: list[tuple[Path, str]] = field(default_factory=list)
    directory: bool = False
    notes: list[str] = field(default_factory=list)


@dataclass
class RunReport:
    written: list[Path] = field(default_factory=list)
    failed: list[tuple[Path, str]] = field(default_factory=list)
    no_railway: list[Path] = field(default_factory=list)
    points: int = 0
    seconds: float = 0.0


def list_tiles(path: Path) -> list[Path]:
    """LAS/LAZ files directly inside ``path``, sorted by name."""
    return sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in SUFFIXES)


def classify_tile(
    tile: Tile, settings: Settings, method: Method | str = Method.classical
) -> tuple[np.ndarray, np.ndarray]:
    """(indices (N,) uint8, probs (N, K) float32) of a tile that has been read."""
    method = Method(method)
    from railseg.classical import classify

    return classify(tile.local_xyz(), tile.classification, settings.classical)


def segment_file(
    src: Path, dst: Path, settings: Settings, method: Method | str = Method.classical
) -> tuple[bool, int]:
    """Segment one tile into ``dst``; returns (any railway class found, points)."""
    tile = read_tile(src, settings.io.chunk_size, keep_records=src.suffix.lower() == ".laz")
    indices, probs = classify_tile(tile, settings, method)
    found = bool(np.isin(indices, classes.RAILWAY_INDICES).any())
    probs = probs if settings.io.write_probabilities else None
    write_prediction(src, dst, indices, probs, settings.io.chunk_size, tile.records)
    return found, len(tile)


def _make_dir(path: Path) -> None:
    if path.exists() and not path.is_dir():
        raise OutputError(f"{path}: output directory is an existing file")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(
            f"{path}: cannot create the output directory ({os_problem(exc)})"
        ) from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f"{path}: output directory is not writable (permission denied)")


def _same(a: Path, b: Path) -> bool:
    return a.resolve() == b.resolve() or (a.exists() and b.exists() and os.path.samefile(a, b))


def plan(inp: Path | str, out: Path | str) -> Plan:
    """Check the input and output paths and pair them, before any tile is read.

    A directory input writes into the directory ``out`` (created if needed). A file input
    writes to ``out``, or into it when ``out`` is a directory or ends with a path separator.
    """
    as_dir = str(out).endswith((os.sep, "/"))
    inp, out = Path(inp), Path(out)
    if not inp.exists():
        raise InputError(inp, "no such file or directory")
    if inp.is_dir():
        tiles = list_tiles(inp)
        if not tiles:
            raise InputError(inp, "directory holds no .las/.laz files")
        _make_dir(out)
        if _same(inp, out):
            raise OutputError(
                f"{out}: output directory is the input directory; refusing to overwrite the inputs"
            )
        return Plan([(t, out / t.name) for t in tiles], directory=True)
    if as_dir or out.is_dir():
        _make_dir(out)
        dst = out / inp.name
    else:
        dst = out
        if dst.is_dir():
            raise OutputError(f"{dst}: output is an existing directory")
        if not dst.parent.is_dir():
            raise OutputError(f"{dst}: output folder {dst.parent} does not exist")
        if not os.access(dst.parent, os.W_OK | os.X_OK):
            raise OutputError(f"{dst}: output folder is not writable (permission denied)")
    if _same(inp, dst):
        raise OutputError(f"{dst}: output path is the input file; refusing to overwrite the input")
    return Plan([(inp, dst)])


def _stopped(exc: Interrupted, report: RunReport, plan_: Plan, current: Path) -> Stopped:
    left = len(plan_.pairs) - len(report.written) - len(report.failed)
    failed = f" ({len(report.failed)} failed)" if report.failed else ""
    return Stopped(
        exc,
        f"finished {len(report.written)} of {len(plan_.pairs)} tile(s){failed}; not written: "
        f"{left} tile(s), from {current.name} on; no partial output is left",
    )


def segment_path(
    plan_: Plan,
    settings: Settings,
    method: Method | str = Method.classical,
    progress: bool = True,
) -> RunReport:
    """Segment every pair of a :class:`Plan`, with a progress bar over tiles.

    Raises :class:`RailsegError` for a single bad file, or after a directory run in which some
    tiles failed (the others are written); on a signal, :class:`Stopped` with a summary.
    """
    from rich.console import Console
    from rich.progress import Progress
    from rich.text import Text

    method = Method(method)
    report, console = RunReport(), Console(stderr=True)
    t0 = time.perf_counter()
    with Progress(console=console, disable=not progress, transient=True) as bar:
        task = bar.add_task(f"{method.value} segmentation", total=len(plan_.pairs))
        for src, dst in plan_.pairs:
            try:
                found, n = segment_file(src, dst, settings, method)
            except KeyboardInterrupt as exc:
                interrupt = exc if isinstance(exc, Interrupted) else Interrupted(2)
                raise _stopped(interrupt, report, plan_, src) from None
            except (RailsegError, OSError, MemoryError) as exc:
                msg = str(exc) if isinstance(exc, RailsegError) else _unexpected(src, exc)
                if not plan_.directory:
                    raise RailsegError(msg) from None
                report.failed.append((src, msg))
                console.print(Text("skipped: ", "red") + Text(msg), soft_wrap=True)
            else:
                report.points += n
                if not found:
                    report.no_railway.append(src)
                    msg = f"{src}: no railway found; every point is 'other'"
                    console.print(Text("warning: ", "yellow") + Text(msg), soft_wrap=True)
                report.written.append(dst)
            bar.advance(task)
    report.seconds = time.perf_counter() - t0
    if report.failed:
        names = ", ".join(p.name for p, _ in report.failed)
        n = len(plan_.pairs)
        raise RailsegError(f"{len(report.failed)} of {n} tiles failed: {names}")
    return report


def _unexpected(src: Path, exc: BaseException) -> str:
    if isinstance(exc, MemoryError):
        return f"{src}: out of memory"
    if isinstance(exc, OSError):
        where = exc.filename or src
        return f"{where}: {os_problem(exc)}"
    return f"{src}: {exc}"


def run_cli(
    inp: Path,
    out: Path,
    method: Method | str = Method.classical,
    variant: Variant | str | None = None,
    config: Path | None = None,
    progress: bool = True,
) -> RunReport:
    """What ``railseg segment`` and ``infer.py`` run: settings, paths, the run, a summary."""
    from rich.console import Console

    from railseg.config import load_settings

    method = Method(method)
    settings = load_settings(config)
    if variant is not None:
        settings.classical = settings.classical.model_copy(
            update={"variant": Variant(variant).value}
        )
    plan_ = plan(inp, out)
    report = segment_path(plan_, settings, method, progress)
    rate = report.points / max(report.seconds, 1e-9)
    Console(stderr=True).print(
        f"wrote {len(report.written)} tile(s) in {report.seconds:.1f} s ({rate / 1e6:.2f} Mpts/s)"
    )
    return report
