"""Run the ``railseg`` command line in-process and return its exit code (0 when it returns)."""

from __future__ import annotations

from railseg.cli import main


def run_cli(args: list) -> int:
    """``railseg ARGS`` in this process; paths and numbers in ``args`` are made strings."""
    try:
        main([str(a) for a in args])
    except SystemExit as exc:
        return exc.code
    return 0
