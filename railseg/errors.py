"""Errors that the command line reports as one line and exit code 2."""

from __future__ import annotations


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
