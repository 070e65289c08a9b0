"""Tiles on Dask: a LocalCluster the run starts and stops, or an existing cluster.

The per-tile function is :func:`railseg.batch.process_tile`; results come back as they finish.
Each worker is one process with one thread, so its memory is that of one tile at a time.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from railseg.batch import Executor, TileJob, TileResult, process_tile
from railseg.errors import RailsegError

#: Dask settings of the LocalCluster that ``--workers N`` starts. Dask sets
#: MALLOC_TRIM_THRESHOLD_ in its workers, which turns off glibc's dynamic mmap threshold: every
#: large array is then mapped and unmapped afresh, and a tile ran 1.6x slower than in-process.
#: Unset (None) here, it is not set at all. The statistical profiler (for a dashboard that is
#: off) cost about 10 % more. The event-loop watchdog of every process ticked each 20 ms, the
#: system and memory monitors sampled every 0.5 s and 0.1 s, and work stealing rebalanced every
#: 0.1 s: an idle 2-worker cluster took 10 % of a core, 1-2 % with these intervals.
QUIET = {
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.system-monitor.disk": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.scheduler.work-stealing": False,
}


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

            with dask.config.set(QUIET):
                cluster = LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=40,
                )
                client = Client(cluster)
            # each worker imports the per-tile code now, not when its first tile arrives
            client.run(_warm, wait=False)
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


async def _warm() -> None:
    """Import the per-tile code (a coroutine, so that ``client.run`` need not wait for it)."""
    import railseg.classical  # noqa: F401
    import railseg.segment  # noqa: F401
