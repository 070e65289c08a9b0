"""What ``railseg segment`` and ``infer.py`` run: settings, checked paths, the run, a summary.

Every path is checked before the first tile is read (:func:`railseg.runplan.plan`). In a
directory run a bad tile is reported and the others go on; the run then fails with exit code
2. A signal stops the run with a line saying what was finished; a rerun resumes it.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from pathlib import Path

from railseg.batch import Executor, RunReport, run_tiles
from railseg.errors import RailsegError
from railseg.runplan import plan
from railseg.segment import Method, Variant, segmenter


def run_cli(
    inp: Path,
    out: Path | str,
    method: Method | str = Method.classical,
    variant: Variant | str | None = None,
    config: Path | None = None,
    progress: bool = True,
    buffer: float | None = None,
    force: bool = False,
    workers: int = 0,
    scheduler: str | None = None,
    model: Path | None = None,
    threads: int | None = None,
) -> RunReport:
    """What ``railseg segment`` and ``infer.py`` run: settings, paths, the run, a summary.

    ``workers`` > 0 runs a pool of that many local processes, ``scheduler`` an existing Dask
    cluster (``"local"``: a Dask LocalCluster of ``workers`` processes, 2 if 0); neither: in
    this process.
    """
    from railseg.config import load_settings

    method = Method(method)
    settings = load_settings(config)
    if variant is not None:
        update = {"variant": Variant(variant).value}
        settings.classical = settings.classical.model_copy(update=update)
    if buffer is not None:
        settings.run = settings.run.model_validate({**settings.run.model_dump(), "buffer": buffer})
    net = {k: v for k, v in (("model", model), ("threads", threads)) if v is not None}
    if net:
        settings.net = settings.net.model_validate({**settings.net.model_dump(), **net})
    if method is Method.net:
        segmenter(settings)  # the model is found, loaded and checked before any tile is read
    plan_ = plan(inp, out)
    if workers or scheduler:
        with executor_for(workers, scheduler) as executor:
            report = run_tiles(plan_, settings, method.value, executor, force, progress)
    else:
        report = run_tiles(plan_, settings, method.value, force=force, progress=progress)
    if report.failed and not plan_.directory:
        raise RailsegError(report.failed[0][1])
    print_summary(report, len(plan_.pairs) + len(plan_.unreadable))
    if report.failed:
        names = ", ".join(p.name for p, _ in report.failed)
        total = len(plan_.pairs) + len(plan_.unreadable)
        raise RailsegError(f"{len(report.failed)} of {total} tiles failed: {names}")
    return report


def executor_for(workers: int, scheduler: str | None) -> AbstractContextManager[Executor]:
    """The executor of ``--workers`` / ``--scheduler`` (see :func:`run_cli`)."""
    from railseg import dask_run

    if scheduler == "local":
        return dask_run.dask_executor(workers or 2)
    if scheduler:
        return dask_run.dask_executor(0, scheduler)
    return dask_run.pool_executor(workers)


def print_summary(report: RunReport, total: int) -> None:
    """One line for a single tile; a table of written, up-to-date and failed tiles for more."""
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    console = Console(stderr=True, highlight=False)
    rate = report.points / max(report.seconds, 1e-9)
    line = (
        f"wrote {len(report.written)} tile(s) in {report.seconds:.1f} s ({rate / 1e6:.2f} Mpts/s)"
    )
    if total <= 1:
        console.print(line)
        return
    table = Table(title="railseg segment", show_header=False)
    table.add_row("written", f"{len(report.written)} of {total}")
    table.add_row("up to date (skipped)", str(len(report.skipped)))
    table.add_row("failed", str(len(report.failed)))
    for _, why in report.failed:
        table.add_row("", Text(why))
    table.add_row("points written", f"{report.points:,}")
    table.add_row("speed", f"{rate / 1e6:.2f} Mpts/s over {report.seconds:.1f} s")
    console.print(table)
