"""The end-to-end demo on synthetic data (``python -m demo``, ``make demo``).

A top-level package beside ``railseg`` and ``synthetic``: it may use both, and ``railseg``
never imports it. :func:`demo.main` is the command line, :func:`demo.pipeline.run` the work.
"""

from __future__ import annotations


def main(argv: list[str] | None = None) -> int:
    """``python -m demo`` in-process: returns the exit code."""
    from demo.cli import main as cli_main

    return cli_main(argv)
