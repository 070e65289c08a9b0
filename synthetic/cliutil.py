"""Argument types and error handling shared by the ``python -m synthetic`` commands."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable


def _positive(cast: Callable, allow_zero: bool = False) -> Callable[[str], float]:
    def parse(text: str):
        try:
            value = cast(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if value < 0 or (value == 0 and not allow_zero):
            raise argparse.ArgumentTypeError(f"must be {'>= 0' if allow_zero else '> 0'}: {text}")
        return value

    return parse


positive_int = _positive(int)
positive_float = _positive(float)
non_negative_int = _positive(int, allow_zero=True)


def run_clean(command: Callable[[list[str]], int], argv: list[str]) -> int:
    """Run a subcommand; a bad input or output path becomes one line and exit code 2."""
    from railseg.errors import RailsegError

    try:
        return command(argv)
    except (RailsegError, OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("aborted", file=sys.stderr)
        return 130
