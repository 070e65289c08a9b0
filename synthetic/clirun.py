"""Run a typer app with railseg's conventions (``python -m synthetic``, ``python -m demo``).

Bad input (a :class:`railseg.errors.RailsegError`, an OS error, a click usage error) is one
line on stderr, ``error: ...``, and exit code 2, never a traceback. Ctrl-C exits 130 and
SIGTERM 143, each with one line. typer returns 130 for a KeyboardInterrupt in non-standalone
mode instead of raising, so the returned code is checked too. Lines are printed literally
(no rich markup), so paths with brackets stay as they are.
"""

from __future__ import annotations

import os
import signal
import sys
import threading

import typer

from railseg.errors import RailsegError, os_problem

_signal: list[int] = []  # the signal that stopped the run, if any


def _on_signal(signum: int, frame: object) -> None:
    _signal.append(signum)
    raise KeyboardInterrupt  # typer turns it into a returned 130; _signal tells which it was


def run_app(app: typer.Typer, argv: list[str] | None = None, help_if_empty: bool = True) -> int:
    """Run ``app``; return the exit code (0, 2 for bad input, 130/143 if stopped).

    ``argv`` defaults to ``sys.argv[1:]``; without arguments the help is shown (exit 2)
    unless ``help_if_empty`` is False.
    """
    args = sys.argv[1:] if argv is None else list(argv)
    if not args and help_if_empty:  # the list of commands, and the exit code of a usage error
        app(args=["--help"], standalone_mode=False)
        return 2
    _signal.clear()
    main_thread = threading.current_thread() is threading.main_thread()
    stops = (signal.SIGINT, signal.SIGTERM)  # SIGINT too: a shell may start us with it ignored
    old = {s: signal.signal(s, _on_signal) for s in stops} if main_thread else {}
    try:
        code = app(args=args, standalone_mode=False)
    except RailsegError as exc:
        return say(f"error: {exc}", exc.exit_code)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return say(f"error: {where}{os_problem(exc)}", 2)
    except (typer.Abort, KeyboardInterrupt):
        code = 130
    except Exception as exc:  # click's usage errors (typer vendors click: match by shape)
        if not (hasattr(exc, "format_message") and hasattr(exc, "exit_code")):
            raise
        return say(f"error: {exc.format_message()} (add --help for the options)", 2)
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    if code == 130:  # typer returns 130 for a KeyboardInterrupt (our SIGTERM raises one too)
        signum = _signal[0] if _signal else signal.SIGINT
        name = signal.Signals(signum).name
        return say(f"interrupted by {name}; the output folder may hold a partial run", 128 + signum)
    return int(code or 0)


def say(line: str, code: int) -> int:
    """Print ``line`` literally on stderr and return ``code``."""
    print(line, file=sys.stderr, flush=True)
    return code


def exit_process(code: int) -> None:
    """Exit with ``code`` (what ``python -m synthetic`` and ``python -m demo`` end with).

    A stopped run (130, 143) leaves at once, after flushing its output: CPython remembers a
    KeyboardInterrupt that crossed an ``exec`` of source text (dataclasses and namedtuples
    build their methods that way) even after it was caught, and then ends the process by
    SIGINT instead of exit code 130; a CI run under load saw it once. Every output is
    written atomically, so nothing is left half-written by leaving early.
    """
    if code in (128 + signal.SIGINT, 128 + signal.SIGTERM):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)
