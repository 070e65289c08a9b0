"""The threads of a run, resolved once from the cores available, the workers and the settings.

Every command that runs onnxruntime asks :func:`onnx_threads` for its intra-op thread count:
the one setting is ``net.threads`` (or a command's ``--threads``, which overrides it); left
unset, the cores this process may run on are shared among the ``workers`` processes of the
run, less the threads that run beside the network in each process (the replay's ICP). So
``--workers 2`` on two cores runs one onnxruntime thread per worker, not two.
"""

from __future__ import annotations

import os


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system tells it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not Linux
        return max(1, os.cpu_count() or 1)


def onnx_threads(requested: int | None, workers: int = 0, beside: int = 0) -> int:
    """onnxruntime intra-op threads per process: ``requested`` when set; else the available
    cores split among ``workers`` processes (0: this process alone), less ``beside`` threads
    busy beside the network in each, and at least one."""
    if requested is not None:
        return max(1, int(requested))
    return max(1, available_cores() // max(1, workers) - max(0, beside))
