"""Errors that the command line reports as one line and an exit code (2 for bad input)."""

from __future__ import annotations

import os
import signal


class RailsegError(Exception):
    """A problem with the user's input, reported without a traceback."""

    exit_code = 2


class InputError(RailsegError):
    """An input file is missing, unreadable, corrupt or inconsistent."""

    def __init__(self, path: object, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class OutputError(RailsegError):
    """An output cannot be written where it was asked for."""


def os_problem(exc: OSError) -> str:
    """The cause of an OS error in words (``permission denied``, ``no space left on device``)."""
    if exc.errno is not None:
        return os.strerror(exc.errno).lower()
    return str(exc) or type(exc).__name__


class Interrupted(BaseException):  # noqa: N818 - not an error: the user stopped the run
    """SIGINT or SIGTERM arrived. A BaseException, so that ``except Exception`` (and typer,
    which turns a KeyboardInterrupt into a silent exit code) lets it through to the CLI, and
    every ``atomic_path`` on the way removes its temporary file."""

    def __init__(self, signum: int, message: str = "") -> None:
        self.signum = signum
        self.exit_code = 128 + signum
        name = signal.Signals(signum).name
        super().__init__(message or f"interrupted by {name}")


def _raise_interrupted(signum: int, frame: object) -> None:
    raise Interrupted(signum)


def install_signal_handlers() -> None:
    """SIGINT (exit 130) and SIGTERM (exit 143) raise :class:`Interrupted` in the main thread."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _raise_interrupted)
