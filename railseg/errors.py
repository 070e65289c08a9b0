"""Errors that the command line reports as one line and an exit code (2 for bad input)."""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator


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


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived (raised by the handlers of :func:`signals_interrupt`).

    A KeyboardInterrupt, so that every parser and ``atomic_path`` on the way treats it as an
    interrupt and removes its temporary file.
    """

    #: set by :func:`railseg.io.atomic_dir.atomic_folder` when it came while the outputs were
    #: moved into place and they all are: the command finished writing
    after_commit: bool = False

    def __init__(self, signum: int) -> None:
        self.signum = signum
        self.exit_code = 128 + signum
        super().__init__(f"interrupted by {signal.Signals(signum).name}")


class Stopped(RailsegError):
    """A run stopped by a signal, with a summary of what was finished (exit 130 or 143)."""

    def __init__(self, interrupt: Interrupted, summary: str) -> None:
        self.exit_code = interrupt.exit_code
        super().__init__(f"{interrupt}: {summary}")


#: The last signal that :func:`signals_interrupt` turned into an :class:`Interrupted`.
last_signal: list[int] = []


#: depth of :func:`interrupts_held` sections in the main thread, and signals held meanwhile
_held: list[int] = []
_pending: list[int] = []
#: set by :func:`record_signals_only`: the command has ended; a signal is recorded, not raised
_ended: list[int] = []


def _raise_interrupted(signum: int, frame: object) -> None:
    last_signal[:] = [signum]
    if _ended:  # the command's outcome is being reported: it must not be cut
        return
    if _held:  # inside interrupts_held: raised when the section ends
        _pending.append(signum)
        return
    _pending.clear()  # raised now: nothing is left for a later section to raise again
    raise Interrupted(signum)


@contextlib.contextmanager
def interrupts_held() -> Iterator[None]:
    """An :class:`Interrupted` that a signal would raise inside is raised on the way out.

    Python runs signal handlers in the main thread, whichever thread the signal reached, so
    this holds them there (elsewhere it does nothing): ``atomic_path`` creates its temporary
    inside, so that no interrupt lands between the file and the code that removes it.
    """
    main = threading.current_thread() is threading.main_thread()
    if main:
        _held.append(1)
    try:
        yield
    finally:
        if main:
            _held.pop()
            if not _held and _pending:
                signum = _pending[-1]
                _pending.clear()
                raise Interrupted(signum)


def record_signals_only() -> None:
    """From now on, until the next :func:`signals_interrupt`, a signal is only recorded in
    :data:`last_signal` (the command has ended and says so; nothing may cut that line)."""
    _ended[:] = [1]


@contextlib.contextmanager
def signals_interrupt(restore: bool = True) -> Iterator[None]:
    """While inside, SIGINT (exit 130) and SIGTERM (exit 143) raise :class:`Interrupted`.

    With ``restore`` the previous handlers come back on the way out (the CLI also runs inside
    test processes); without, this process keeps recording signals to its end, so a late one
    cannot kill it between its last line and its exit.
    """
    sigs = (signal.SIGINT, signal.SIGTERM)
    last_signal.clear()
    _ended.clear()
    old = [signal.signal(s, _raise_interrupted) for s in sigs]
    try:
        yield
    finally:
        if restore:
            for s, h in zip(sigs, old, strict=True):
                signal.signal(s, h)
            _ended.clear()
