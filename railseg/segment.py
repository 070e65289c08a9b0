"""Segment a LAS/LAZ file or a directory of tiles and write the predictions.

Outputs keep the contract of ``docs/architecture.md`` (LAS 1.4, every point and dimension
kept, ``prob_<class>`` and ``entropy`` extra dims), written atomically by
:func:`railseg.io.las.write_prediction`. Every path is checked before the first tile is read
(:func:`railseg.runplan.plan`). In a directory run a bad tile is reported and the others go
on; the run then fails with exit code 2. A signal stops the run with a line saying what was
finished.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path

import numpy as np

from railseg import classes
from railseg.config import Settings
from railseg.errors import Interrupted, RailsegError, Stopped, os_problem
from railseg.io.las import Tile, read_tile, write_prediction
from railseg.runplan import Plan, plan


class Method(StrEnum):
    """How tiles are segmented."""

    classical = "classical"


class Variant(StrEnum):
    """Which classical pipeline runs."""

    robust = "robust"
    seed = "seed"


@dataclass
class RunReport:
    written: list[Path] = field(default_factory=list)
    failed: list[tuple[Path, str]] = field(default_factory=list)
    no_railway: list[Path] = field(default_factory=list)
    points: int = 0
    seconds: float = 0.0


def classify_tile(
    tile: Tile, settings: Settings, method: Method | str = Method.classical
) -> tuple[np.ndarray, np.ndarray]:
    """(indices (N,) uint8, probs (N, K) float32) of a tile that has been read."""
    Method(method)  # the only method today; the network joins here
    from railseg.classical import classify

    return classify(tile.local_xyz(), tile.classification, settings.classical)


def segment_file(
    src: Path, dst: Path, settings: Settings, method: Method | str = Method.classical
) -> tuple[bool, int]:
    """Segment one tile into ``dst``; returns (any railway class found, points).

    The file is opened and decoded once: the :class:`Tile` carries its records to the writer.
    """
    tile = read_tile(src, settings.io.chunk_size)
    indices, probs = classify_tile(tile, settings, method)
    found = bool(np.isin(indices, classes.RAILWAY_INDICES).any())
    probs = probs if settings.io.write_probabilities else None
    write_prediction(tile, dst, indices, probs)
    return found, len(tile)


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
    """Segment every pair of a :class:`~railseg.runplan.Plan`, with a progress bar over tiles.

    Raises :class:`RailsegError` for a single bad file, or after a directory run in which some
    tiles failed (the others are written); on a signal, :class:`Stopped` with a summary.
    """
    from rich.console import Console
    from rich.progress import Progress
    from rich.text import Text

    method = Method(method)
    report, console = RunReport(), Console(stderr=True)
    for note in plan_.notes:
        console.print(Text("note: ", "cyan") + Text(note), soft_wrap=True)
    for path, why in plan_.skipped:
        bad = (path, why) in plan_.unreadable  # counts as a failed tile; a subfolder does not
        if bad:
            report.failed.append((path, f"{path}: {why}"))
        console.print(Text("skipped: ", "red" if bad else "yellow") + Text(f"{path}: {why}"))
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
        n = len(plan_.pairs) + len(plan_.unreadable)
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
    out: Path | str,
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
