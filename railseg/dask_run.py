"""Tiles on Dask: a LocalCluster the run starts and stops, or an existing cluster.

The per-tile function is :func:`railseg.batch.process_tile`; results come back as they finish.
Each worker is one process with one thread, so its memory is that of one tile at a time.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from railseg.batch import Executor, TileJob, TileResult, process_tile
from railseg.errors import RailsegError


@contextlib.contextmanager
def dask_executor(workers: int = 0, scheduler: str | None = None) -> Iterator[Executor]:
    """An executor mapping jobs over Dask; ``scheduler`` (an address) wins over ``workers``."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise RailsegError("Dask is not installed: pip install 'dask[distributed]'") from None
    cluster = None
    try:
        if scheduler:
            try:
                client = Client(scheduler, timeout="10s")
            except OSError as exc:
                raise RailsegError(
                    f"{scheduler}: cannot reach the Dask scheduler ({exc})"
                ) from None
        else:
            import dask

            # Dask sets MALLOC_TRIM_THRESHOLD_ in its workers, which turns off glibc's dynamic
            # mmap threshold: every large array is then mapped and unmapped afresh, and a tile
            # ran 1.6x slower than in-process. Unset (None) here, it is not set at all. The
            # statistical profiler (for a dashboard that is off) cost about 10 % more.
            quiet = {
                "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                "distributed.worker.profile.enabled": False,
            }
            with dask.config.set(quiet):
                cluster = LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=40,
                )
            client = Client(cluster)
    except RailsegError:
        raise
    except Exception as exc:  # noqa: BLE001 - a cluster that does not start is one line
        raise RailsegError(f"cannot start a Dask cluster ({exc})") from None

    def run(jobs: list[TileJob]) -> Iterator[TileResult]:
        from dask.distributed import as_completed

        futures = client.map(process_tile, jobs, pure=False)
        try:
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            client.cancel(futures)

    try:
        yield run
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
