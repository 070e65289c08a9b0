"""What ``railseg segment`` and ``infer.py`` run: settings, checked paths, the run, a summary.

Every path is checked before the first tile is read (:func:`railseg.survey.runplan.plan`). In a
directory run a bad tile is reported and the others go on; the run then fails with exit code
2. A signal stops the run with a line saying what was finished; a rerun resumes it.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from railseg.errors import RailsegError
from railseg.segment_tile import Method, Variant, segmenter
from railseg.survey.batch import Executor, RunReport, run_tiles
from railseg.survey.runplan import plan

if TYPE_CHECKING:
    from railseg.config import Settings


@dataclass(frozen=True)
class SegmentRequest:
    """What ``railseg segment`` (and ``infer.py``) was asked to do; None: the setting's value.

    ``workers`` > 0 runs a pool of that many local processes, ``scheduler`` an existing Dask
    cluster (``"local"``: a Dask LocalCluster of ``workers`` processes, 2 if 0); neither: in
    this process. ``threads`` overrides ``net.threads`` (onnxruntime threads per process).
    """

    input: Path
    output: Path | str  # a str keeps the trailing "/" of "make this directory"
    method: Method = Method.classical
    variant: Variant | None = None
    config: Path | None = None
    progress: bool = True
    buffer: float | None = None
    force: bool = False
    workers: int = 0
    scheduler: str | None = None
    model: Path | None = None
    threads: int | None = None


def settings_for(req: SegmentRequest) -> Settings:
    """The effective settings of a request: the config file, then the command's options; the
    onnxruntime threads resolved once for the run's processes (:mod:`railseg.threads`)."""
    from railseg.config import load_settings
    from railseg.threads import onnx_threads

    settings = load_settings(req.config)
    if req.variant is not None:
        update = {"variant": Variant(req.variant).value}
        settings.classical = settings.classical.model_copy(update=update)
    if req.buffer is not None:
        run = {**settings.run.model_dump(), "buffer": req.buffer}
        settings.run = settings.run.model_validate(run)
    workers = req.workers or (2 if req.scheduler == "local" else 0)
    threads = req.threads if req.threads is not None else settings.net.threads
    net = {**settings.net.model_dump(), "threads": onnx_threads(threads, workers)}
    if req.model is not None:
        net["model"] = req.model
    settings.net = settings.net.model_validate(net)
    return settings


def run_cli(req: SegmentRequest) -> RunReport:
    """What ``railseg segment`` and ``infer.py`` run: settings, paths, the run, a summary."""
    method = Method(req.method)
    settings = settings_for(req)
    if method is not Method.classical:
        segmenter(settings)  # the model is found, loaded and checked before any tile is read
    made = not Path(req.output).exists()
    plan_ = plan(req.input, req.output)
    try:
        if req.workers or req.scheduler:
            with executor_for(req.workers, req.scheduler) as executor:
                report = run_tiles(plan_, settings, method.value, executor, req.force, req.progress)
        else:
            report = run_tiles(
                plan_, settings, method.value, force=req.force, progress=req.progress
            )
    except BaseException:
        if made:  # a run that failed before writing leaves no empty output folder
            _remove_empty(Path(req.output))
        raise
    if report.failed and not plan_.directory:
        raise RailsegError(report.failed[0][1])
    print_summary(report, len(plan_.pairs) + len(plan_.unreadable))
    print_agreement(report)
    if report.failed:
        names = ", ".join(p.name for p, _ in report.failed)
        total = len(plan_.pairs) + len(plan_.unreadable)
        raise RailsegError(f"{len(report.failed)} of {total} tiles failed: {names}")
    return report


def _remove_empty(folder: Path) -> None:
    try:
        if folder.is_dir() and not folder.is_symlink() and not any(folder.iterdir()):
            folder.rmdir()
    except OSError:
        pass


def executor_for(workers: int, scheduler: str | None) -> AbstractContextManager[Executor]:
    """The executor of ``--workers`` / ``--scheduler`` (see :func:`run_cli`)."""
    from railseg.survey import dask_run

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


def print_agreement(report: RunReport, most: int = 20) -> None:
    """The network's agreement with the classical teacher per tile and railway class (each
    tile's is in the output folder's manifest too); past ``most`` tiles, the lowest and the
    median of each class."""
    if not report.checks:
        return
    import numpy as np
    from rich.console import Console
    from rich.table import Table

    checks = sorted(report.checks.items(), key=lambda kv: str(kv[0]))
    names = list(checks[0][1]["agreement"])
    table = Table(title="network vs classical teacher (IoU on the teacher's confident points)")
    table.add_column("tile", overflow="fold")
    taken = [c.get("from_rules") for _, c in checks]  # auto only
    auto = any(v is not None for v in taken)
    cols = [*(n.removesuffix("_wire") for n in names), "rules used for"]
    for col in cols + ["points from rules"] * auto:
        table.add_column(col, justify="right")

    def cell(v: float | None) -> str:
        return "-" if v is None else f"{v:.2f}"

    def percent(v: float | None) -> list[str]:  # the last column, with auto
        return ["-" if v is None else f"{100 * v:.1f} %"] * auto

    rows = checks if len(checks) <= most else []
    for src, c in rows:
        table.add_row(
            Path(src).name,
            *(cell(c["agreement"][k]) for k in names),
            ", ".join(c["fallback"]),
            *percent(c.get("from_rules")),
        )
    if not rows:
        for label, fn in (("lowest", np.min), ("median", np.median)):
            vals = []
            for k in names:
                got = [c["agreement"][k] for _, c in checks if c["agreement"][k] is not None]
                vals.append(cell(float(fn(got)) if got else None))
            n_fell = sum(bool(c["fallback"]) for _, c in checks)
            first = label == "lowest"
            most_taken = f"at most {100 * max(v or 0.0 for v in taken):.1f} %"
            table.add_row(
                f"{label} of {len(checks)}",
                *vals,
                f"{n_fell} tiles" if first else "",
                *[most_taken if first else ""] * auto,
            )
    Console(stderr=True, highlight=False).print(table)
