"""Segment a LAS/LAZ file or a directory of tiles and write the predictions.

Outputs follow DESIGN.md (LAS 1.4, every point and dimension kept, ``prob_<class>`` and
``entropy`` extra dims), written atomically by :func:`railseg.io.las.write_prediction`. In a
directory run a bad tile is reported and skipped; the run then fails with exit code 2.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railseg import classes
from railseg.config import Settings
from railseg.errors import InputError, RailsegError
from railseg.io.las import Tile, read_tile, write_prediction

log = logging.getLogger(__name__)
SUFFIXES = (".las", ".laz")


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
    tile: Tile, settings: Settings, method: str = "classical"
) -> tuple[np.ndarray, np.ndarray]:
    """(indices (N,) uint8, probs (N, K) float32) of a tile that has been read."""
    if method != "classical":
        raise InputError(method, "unknown method; available: classical")
    from railseg.classical import classify

    return classify(tile.local_xyz(), tile.classification, settings.classical)


def segment_file(
    src: Path, dst: Path, settings: Settings, method: str = "classical"
) -> tuple[bool, int]:
    """Segment one tile into ``dst``; returns (any railway class found, points).

    A LAZ tile keeps its raw records from the read, so it is decompressed only once.
    """
    tile = read_tile(src, settings.io.chunk_size, keep_records=src.suffix.lower() == ".laz")
    indices, probs = classify_tile(tile, settings, method)
    found = bool(np.isin(indices, classes.RAILWAY_INDICES).any())
    probs = probs if settings.io.write_probabilities else None
    write_prediction(src, dst, indices, probs, settings.io.chunk_size, tile.records)
    return found, len(tile)


def _pairs(inp: Path, out: Path) -> list[tuple[Path, Path]]:
    if not inp.exists():
        raise InputError(inp, "no such file or directory")
    if inp.is_dir():
        tiles = list_tiles(inp)
        if not tiles:
            raise InputError(inp, "directory holds no .las/.laz files")
        out.mkdir(parents=True, exist_ok=True)
        return [(t, out / t.name) for t in tiles]
    if out.is_dir():
        return [(inp, out / inp.name)]
    return [(inp, out)]


def segment_path(
    inp: Path | str,
    out: Path | str,
    settings: Settings,
    method: str = "classical",
    progress: bool = True,
) -> RunReport:
    """Segment a file or every tile of a directory, with a progress bar over tiles.

    Raises :class:`RailsegError` for a single bad file, or after a directory run in which some
    tiles failed (the others are written).
    """
    from rich.console import Console
    from rich.progress import Progress

    pairs = _pairs(Path(inp), Path(out))
    report, console = RunReport(), Console(stderr=True)
    t0 = time.perf_counter()
    with Progress(console=console, disable=not progress, transient=True) as bar:
        task = bar.add_task(f"{method} segmentation", total=len(pairs))
        for src, dst in pairs:
            try:
                found, n = segment_file(src, dst, settings, method)
                report.points += n
                if not found:
                    report.no_railway.append(src)
                    msg = f"{src}: no railway found; every point is 'other'"
                    console.print(f"[yellow]warning:[/yellow] {msg}", soft_wrap=True)
                report.written.append(dst)
            except RailsegError as exc:
                if len(pairs) == 1:
                    raise
                report.failed.append((src, str(exc)))
                console.print(f"[red]skipped:[/red] {exc}", highlight=False, soft_wrap=True)
            bar.advance(task)
    report.seconds = time.perf_counter() - t0
    if report.failed:
        names = ", ".join(p.name for p, _ in report.failed)
        raise RailsegError(f"{len(report.failed)} of {len(pairs)} tiles failed: {names}")
    return report


def run_cli(
    inp: Path,
    out: Path,
    method: str = "classical",
    variant: str | None = None,
    config: Path | None = None,
    progress: bool = True,
) -> RunReport:
    """What ``railseg segment`` and ``infer.py`` run: settings, variant override, summary."""
    from rich.console import Console

    from railseg.config import load_settings

    settings = load_settings(config)
    if variant is not None:
        if variant not in ("robust", "seed"):
            raise InputError(variant, "unknown variant; use robust or seed")
        settings.classical.variant = variant
    report = segment_path(inp, out, settings, method, progress)
    rate = report.points / max(report.seconds, 1e-9)
    Console(stderr=True).print(
        f"wrote {len(report.written)} tile(s) in {report.seconds:.1f} s ({rate / 1e6:.2f} Mpts/s)"
    )
    return report
