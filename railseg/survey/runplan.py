"""The paths of a run, checked before the first tile is read.

``plan(input, output)`` pairs every input tile with its output path. It refuses, with one
line, a missing input, an output folder that is a file or cannot be made or written, an output
that is an input, and a ``.copc.laz`` output name (laspy cannot write COPC). It removes stale
temporary files that a killed run left in the output folder, and says so.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from railseg.errors import InputError, OutputError, os_problem
from railseg.io.atomic import clean_stale_temps, same_file
from railseg.io.atomic_dir import check_outside
from railseg.io.paths import check_output_name, is_copc, list_tiles, output_name


@dataclass
class Plan:
    """The (input, output) pairs of a run, with what was skipped and notes for the user."""

    pairs: list[tuple[Path, Path]]
    skipped: list[tuple[Path, str]] = field(default_factory=list)
    directory: bool = False
    notes: list[str] = field(default_factory=list)

    @property
    def unreadable(self) -> list[tuple[Path, str]]:
        """Skipped entries that are tiles which cannot be read (not subfolders)."""
        return [(p, why) for p, why in self.skipped if "directory" not in why]


def plan(inp: Path | str, out: Path | str) -> Plan:
    """Check the input and output paths and pair them, before any tile is read.

    A directory input writes into the directory ``out`` (created if needed). A file input
    writes to ``out``, or into it when ``out`` is a directory or ends with a path separator.
    """
    as_dir = str(out).endswith((os.sep, "/"))
    inp, out = Path(inp), Path(out)
    notes: list[str] = []
    if not inp.exists():
        raise InputError(inp, "no such file or directory")
    if inp.is_dir():
        listing = list_tiles(inp)
        found = Plan(listing.tiles, listing.skipped, directory=True, notes=notes)
        if not listing.tiles and not found.unreadable:
            raise InputError(inp, "directory holds no .las/.laz files")
        check_outside(out, [inp], "output folder")  # its tiles would be read as inputs next run
        found.pairs = [(t, out / output_name(t)) for t in listing.tiles]
        _check_unique(found.pairs)
        _make_dir(out, notes)
        _copc_note([t for t in listing.tiles if is_copc(t)], notes)
        return found
    if as_dir or out.is_dir():
        _make_dir(out, notes)
        dst = out / output_name(inp)
    else:
        dst = out
        if not dst.parent.is_dir():
            raise OutputError(f"{dst}: output folder {dst.parent} does not exist")
        if not _writable(dst.parent):
            raise OutputError(f"{dst}: output folder is not writable (permission denied)")
        check_output_name(dst)
        _clean(dst.parent, notes)
    if same_file(inp, dst):
        raise OutputError(f"{dst}: output path is the input file; refusing to overwrite the input")
    if dst.is_dir():
        raise OutputError(f"{dst}: output is an existing directory")
    _copc_note([inp] if is_copc(inp) else [], notes)
    return Plan([(inp, dst)], notes=notes)


def _check_unique(pairs: list[tuple[Path, Path]]) -> None:
    """Refuse two inputs with one output name (``a.copc.laz`` and ``a.laz`` both give a.laz)."""
    seen: dict[Path, Path] = {}
    for src, dst in pairs:
        if dst in seen:
            raise OutputError(f"{dst}: both {seen[dst].name} and {src.name} would be written here")
        seen[dst] = src


def _make_dir(path: Path, notes: list[str]) -> None:
    """Create the output directory if needed, check that it is writable, clear stale temps."""
    if path.exists() and not path.is_dir():
        raise OutputError(f"{path}: output directory is an existing file")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(
            f"{path}: cannot create the output directory ({os_problem(exc)})"
        ) from None
    if not _writable(path):
        raise OutputError(f"{path}: output directory is not writable (permission denied)")
    _clean(path, notes)


def _clean(folder: Path, notes: list[str]) -> None:
    stale = clean_stale_temps(folder)
    if stale:
        names = ", ".join(p.name for p in stale)
        notes.append(f"{folder}: removed {len(stale)} stale temporary file(s): {names}")


def _writable(folder: Path) -> bool:
    return os.access(folder, os.W_OK | os.X_OK)


def _copc_note(copc: list[Path], notes: list[str]) -> None:
    if copc:
        names = ", ".join(f"{p.name} -> {output_name(p)}" for p in copc[:3])
        more = f" and {len(copc) - 3} more" if len(copc) > 3 else ""
        notes.append(f"COPC input is written as plain LAZ 1.4 (no COPC writer): {names}{more}")
