"""Tiles on many processes: a local process pool (``--workers N``), a Dask LocalCluster
(``--scheduler local``) or an existing Dask cluster (``--scheduler ADDRESS``).

The per-tile function is :func:`railseg.survey.batch.process_tile`; results come back as they
finish, the largest tiles (by file size) sent first so that no big tile is left for the end. Each
worker is one process running one tile at a time, so its memory is that of one tile.
"""

from __future__ import annotations

import contextlib
import multiprocessing
from collections.abc import Iterator

from railseg.errors import RailsegError
from railseg.survey.batch import Executor, TileJob, TileResult, process_tile

#: What the process pool's fork server imports once; each worker is a fork of it.
PRELOAD = ["railseg.survey.batch", "railseg.segment_tile", "railseg.classical.pipeline"]


def largest_first(jobs: list[TileJob]) -> list[TileJob]:
    """The jobs by decreasing input size (stable: equal sizes keep their order)."""
    return sorted(jobs, key=lambda j: -j.size)


@contextlib.contextmanager
def pool_executor(workers: int, threads: int | None = 1) -> Iterator[Executor]:
    """An executor over ``workers`` local processes (``concurrent.futures``, fork server).

    Unlike a Dask LocalCluster it has no scheduler, nanny or event loop in the driver: it
    starts in about 0.1 s after the fork server has imported railseg once. A worker that dies
    (killed, out of memory) stops the run with one line; a rerun resumes it. ``threads``
    caps the BLAS and LAZ codec threads of each worker (None: the libraries' defaults): the
    workers are the parallelism, and idle BLAS threads spin on the cores the others need.
    """
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(PRELOAD)
    from multiprocessing import forkserver

    forkserver.ensure_running()  # it imports railseg while the driver reads the headers
    init = (_limit_threads, (threads,)) if threads else (None, ())
    pool = ProcessPoolExecutor(workers, mp_context=ctx, initializer=init[0], initargs=init[1])

    def run(jobs: list[TileJob]) -> Iterator[TileResult]:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        futures = [pool.submit(process_tile, job) for job in largest_first(jobs)]
        try:
            for fut in as_completed(futures):
                try:
                    yield fut.result()
                except BrokenProcessPool:
                    raise RailsegError(
                        "a worker process died (killed, or out of memory?); run the same "
                        "command again to finish"
                    ) from None
        finally:
            for fut in futures:
                fut.cancel()

    stopped = True
    try:
        yield run
        stopped = False
    finally:
        if stopped:  # an interrupt or an error: the tiles running now are not waited for
            for proc in list(getattr(pool, "_processes", {}).values()):
                proc.terminate()  # a temporary it leaves is removed by the next run
        pool.shutdown(wait=True, cancel_futures=True)


def _limit_threads(threads: int) -> None:
    """In a pool worker, before its first tile: at most ``threads`` threads in OpenBLAS (and
    any OpenMP library) and in the LAZ codec (lazrs's rayon pool reads RAYON_NUM_THREADS when
    it first decodes). Outputs do not depend on these counts."""
    import os

    os.environ["RAYON_NUM_THREADS"] = str(threads)
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - scikit-learn brings it
        return
    threadpool_limits(threads)


#: Dask settings of the LocalCluster that ``--scheduler local`` starts. Dask sets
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

        futures = client.map(process_tile, largest_first(jobs), pure=False)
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
    import railseg.classical.pipeline  # noqa: F401
    import railseg.segment_tile  # noqa: F401
