"""Runs over many tiles: resumable through the manifest, buffered by neighbours, in-process or
on Dask.

:func:`process_tile` is a pure per-tile function (a :class:`TileJob` in, a :class:`TileResult`
out, errors returned rather than raised), so a Dask cluster can map it. The driver
(:func:`run_tiles`) keeps the manifest, the progress bar and the final report.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from railseg.config import Settings, dump_settings
from railseg.errors import Interrupted, RailsegError, Stopped, os_problem
from railseg.io.buffer import STRIPS, begin_run
from railseg.segment_tile import Method, model_path
from railseg.survey.manifest import Entry, Manifest, digest, file_digest
from railseg.survey.neighbours import TileInfo, duplicate_groups, neighbour_table
from railseg.survey.runplan import Plan


@dataclass(frozen=True)
class TileJob:
    """Everything one tile's run needs (picklable, for worker processes)."""

    src: Path
    dst: Path
    settings: Settings
    method: str
    neighbours: tuple[Path, ...] = ()
    size: int = -1  # the input's size and mtime when the run was planned (-1: not checked)
    mtime_ns: int = -1
    run: str = ""  # the run's token: a worker keeps neighbours' border strips for one run


@dataclass
class TileResult:
    src: Path
    dst: Path
    ok: bool
    found: bool = False
    points: int = 0
    seconds: float = 0.0
    error: str = ""
    notes: list[str] = field(default_factory=list)
    size: int = -1  # the input's identity the output was made from (for the manifest)
    mtime_ns: int = -1
    checks: dict = field(default_factory=dict)  # the network's agreement with the teacher


@dataclass
class RunReport:
    written: list[Path] = field(default_factory=list)
    failed: list[tuple[Path, str]] = field(default_factory=list)
    skipped: list[Path] = field(default_factory=list)  # up to date in the manifest
    no_railway: list[Path] = field(default_factory=list)
    checks: dict[Path, dict] = field(default_factory=dict)  # per written tile (network runs)
    points: int = 0
    seconds: float = 0.0


def process_tile(job: TileJob) -> TileResult:
    """Segment one tile; every user-facing failure comes back in the result.

    A tile whose size or modification time differs from the job's (checked before it is read
    and after its output is written) fails, and an output made from it is removed: the
    manifest records the failure, so the next run redoes it.
    """
    from railseg.segment_tile import segment_file

    begin_run(job.run)
    t0, notes, checks = time.perf_counter(), [], {}
    planned = (job.size, job.mtime_ns)
    if job.size >= 0 and _stat(job.src) != planned:
        return TileResult(job.src, job.dst, False, error=_changed(job.src, "not read"))
    try:
        found, n = segment_file(
            job.src, job.dst, job.settings, job.method, job.neighbours, notes, checks
        )
        if job.size >= 0 and _stat(job.src) != planned:
            job.dst.unlink(missing_ok=True)
            return TileResult(job.src, job.dst, False, error=_changed(job.src, "output removed"))
    except RailsegError as exc:
        return TileResult(job.src, job.dst, False, error=str(exc), notes=notes)
    except MemoryError:
        return TileResult(job.src, job.dst, False, error=f"{job.src}: out of memory")
    except OSError as exc:
        where = exc.filename or job.src
        return TileResult(job.src, job.dst, False, error=f"{where}: {os_problem(exc)}")
    res = TileResult(job.src, job.dst, True, found, n, time.perf_counter() - t0, notes=notes)
    res.checks = checks
    res.size, res.mtime_ns = planned
    return res


def _changed(src: Path, what: str) -> str:
    return (
        f"{src}: changed during the run (size or modification time differs from when the run "
        f"was planned); {what}; run again to redo it"
    )


def output_identity(settings: Settings, method: Method | str) -> tuple[str, str]:
    """(settings hash, model hash) that a tile's output depends on, for the manifest.

    Only the sections the method reads are hashed: the classical method reads ``io``,
    ``run`` (the buffer) and ``classical``; the network reads ``io`` and its model, whose
    bytes are hashed (a model replaced at the same path reruns every tile). The network
    classifies a tile in overlapping blocks of its own and reads no neighbour, so
    ``run.buffer`` and the runtime's thread count leave its outputs, and its hash, alone.
    """
    if Method(method) is Method.net:
        read = {"io": settings.io}
        model = file_digest(model_path(settings))
    else:
        read = {"io": settings.io, "run": settings.run, "classical": settings.classical}
        model = "none"
    text = "".join(f"{name}:\n{dump_settings(sec)}" for name, sec in read.items())
    return digest(text + Method(method).value), model


def tile_infos(tiles: list[Path]) -> list[TileInfo]:
    """The header summaries of the tiles that can be read (the others report themselves)."""
    from railseg.survey.catalog import tile_info

    infos = []
    for t in tiles:
        try:
            infos.append(tile_info(t))
        except (RailsegError, OSError):
            continue  # the tile's own run reports it
    return infos


def duplicate_notes(infos: list[TileInfo], most: int = 10) -> list[str]:
    """One line per group of tiles that cover the same footprint (``most`` lines and names per
    line at most; ``railseg catalog`` lists them all)."""
    groups = duplicate_groups(infos)
    lines = []
    for g in groups[:most]:
        names = ", ".join(t.path.name for t in g[:most])
        more = f" and {len(g) - most} more" if len(g) > most else ""
        lines.append(
            f"duplicate tiles (same footprint): {names}{more}; all are written, none is read "
            "as another's context"
        )
    if len(groups) > most:
        lines.append(f"{len(groups) - most} more groups of duplicate tiles: railseg catalog")
    return lines


Executor = Callable[[list[TileJob]], Iterator[TileResult]]


def serial(jobs: list[TileJob]) -> Iterator[TileResult]:
    """Run the jobs one after the other in this process."""
    for job in jobs:
        yield process_tile(job)


def run_tiles(
    plan: Plan,
    settings: Settings,
    method: str,
    executor: Executor = serial,
    force: bool = False,
    progress: bool = True,
) -> RunReport:
    """Run every pair of ``plan`` not yet current in the output folder's manifest."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn
    from rich.text import Text

    console, report = Console(stderr=True), RunReport()

    def say(label: str, style: str, msg: str) -> None:
        console.print(Text(f"{label}: ", style) + Text(msg), soft_wrap=True)

    infos = tile_infos([s for s, _ in plan.pairs]) if plan.directory else []
    for note in plan.notes + duplicate_notes(infos):
        say("note", "cyan", note)
    for path, why in plan.skipped:
        bad = (path, why) in plan.unreadable  # counts as a failed tile; a subfolder does not
        if bad:
            report.failed.append((path, f"{path}: {why}"))
        say("skipped", "red" if bad else "yellow", f"{path}: {why}")
    manifest = Manifest.load(plan.pairs[0][1].parent) if plan.directory and plan.pairs else None
    sett, model = output_identity(settings, method)
    todo = []
    for src, dst in plan.pairs:
        if manifest is not None and not force and manifest.current(src, dst, sett, model):
            report.skipped.append(dst)
        else:
            todo.append((src, dst))
    # the network alone reads no neighbour (output_identity; its teacher's agreement is
    # measured without context)
    context = Method(method) is not Method.net
    buffer = settings.run.buffer if plan.directory and context else 0.0
    near = neighbour_table(infos, buffer) if buffer > 0 else {}
    known = {t.path: (t.size, t.mtime_ns) for t in infos}
    run = uuid.uuid4().hex
    jobs = [
        TileJob(s, d, settings, method, near.get(s, ()), *known.get(s, _stat(s)), run=run)
        for s, d in todo
    ]
    t0 = time.perf_counter()
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn())
    with Progress(*columns, console=console, disable=not progress, transient=True) as bar:
        task = bar.add_task(f"{method} segmentation", total=len(jobs))
        results = executor(jobs)
        try:
            for res in results:
                _account(res, report, manifest, (sett, model), say, plan.directory)
                bar.advance(task)
        except KeyboardInterrupt as exc:
            interrupt = exc if isinstance(exc, Interrupted) else Interrupted(2)
            _close(results)
            _flush(manifest, say)
            raise _stopped(interrupt, report, len(plan.pairs)) from None
    _flush(manifest, say)
    STRIPS.clear()  # the neighbours' strips this process kept (a serial run's)
    report.seconds = time.perf_counter() - t0
    return report


def _account(
    res: TileResult,
    report: RunReport,
    manifest: Manifest | None,
    hashes: tuple[str, str],
    say: Callable[[str, str, str], None],
    print_failure: bool,
) -> None:
    """Count one result, print its notes, record it in the manifest (a single-file run raises
    its failure afterwards instead of printing it)."""
    for note in res.notes:
        say("warning", "yellow", note)
    if res.ok:
        report.written.append(res.dst)
        if res.checks:
            report.checks[res.src] = res.checks
        report.points += res.points
        if not res.found:
            report.no_railway.append(res.src)
            say("warning", "yellow", f"{res.src}: no railway found; every point is 'other'")
    else:
        report.failed.append((res.src, res.error))
        if print_failure:
            say("skipped", "red", res.error)
    if manifest is not None:
        size, mtime = (res.size, res.mtime_ns) if res.ok and res.size >= 0 else _stat(res.src)
        status = "done" if res.ok else "failed"
        entry = Entry(str(res.src), str(res.dst), size, mtime, *hashes, status, res.error)
        entry.seconds, entry.points = round(res.seconds, 3), res.points
        if res.ok and res.checks:
            entry.agreement, entry.fallback = res.checks["agreement"], res.checks["fallback"]
            entry.from_rules = res.checks.get("from_rules")
        manifest.record_or_warn(entry, lambda msg: say("warning", "yellow", msg))


def _flush(manifest: Manifest | None, say: Callable[[str, str, str], None]) -> None:
    """Save the manifest entries recorded since its last save."""
    if manifest is not None:
        manifest.flush_or_warn(lambda msg: say("warning", "yellow", msg))


def _stat(path: Path) -> tuple[int, int]:
    try:
        st = path.stat()
    except OSError:
        return -1, -1
    return st.st_size, st.st_mtime_ns


def _close(results: Iterable[TileResult]) -> None:
    close = getattr(results, "close", None)
    if close is not None:
        close()


def _stopped(exc: Interrupted, report: RunReport, total: int) -> Stopped:
    done = len(report.written) + len(report.skipped)
    failed = f" ({len(report.failed)} failed)" if report.failed else ""
    return Stopped(
        exc,
        f"finished {done} of {total} tile(s){failed}; not written: "
        f"{total - done - len(report.failed)} tile(s); no partial output is left; "
        "run the same command again to finish",
    )
