"""``python -m railseg``: a signal that comes while the command line is still importing stops
it with the usual exit code (130, 143) and one line, before anything is read or written."""

import signal
import sys


def _early(signum: int, _frame: object) -> None:
    name = signal.Signals(signum).name
    sys.stderr.write(f"interrupted by {name} while starting; nothing was read or written\n")
    sys.exit(128 + signum)


def run() -> None:
    """The ``railseg`` console script and ``python -m railseg``: handlers first, then the CLI."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _early)
    from railseg.cli import entry

    entry()


if __name__ == "__main__":
    run()
