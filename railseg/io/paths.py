"""Which files of a folder are tiles, and what their outputs are called.

Tiles are ``.las``, ``.laz`` and ``.copc.laz`` files (any case). Every entry that looks like a
candidate but is not taken (a folder, a broken link, an unreadable tile) is named with the
reason in :attr:`TileListing.skipped`; other files are ignored (logged at debug level).
"""

from __future__ import annotations

import logging
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path

from railseg.errors import InputError, OutputError

log = logging.getLogger(__name__)

TILE_SUFFIXES = (".copc.laz", ".las", ".laz")


@dataclass
class TileListing:
    """The tiles of a folder, sorted by name, and the entries skipped with the reason."""

    tiles: list[Path] = field(default_factory=list)
    skipped: list[tuple[Path, str]] = field(default_factory=list)


def tile_suffix(path: Path | str) -> str | None:
    """The tile suffix of a name (``.las``, ``.laz``, ``.copc.laz``; lower case), or None."""
    name = Path(path).name.lower()
    return next((s for s in TILE_SUFFIXES if name.endswith(s) and len(name) > len(s)), None)


def tile_stem(path: Path | str) -> str:
    """The name without its tile suffix (``a.copc.laz`` → ``a``)."""
    name = Path(path).name
    suffix = tile_suffix(name)
    return name[: -len(suffix)] if suffix else Path(name).stem


def is_copc(path: Path | str) -> bool:
    """Whether a name ends in ``.copc.laz`` (any case)."""
    return tile_suffix(path) == ".copc.laz"


def output_name(src: Path | str) -> str:
    """The output file name for input ``src``: ``X.copc.laz`` → ``X.laz`` (COPC is not
    written), any other name unchanged."""
    name = Path(src).name
    return f"{tile_stem(name)}.laz" if is_copc(name) else name


def check_output_name(dst: Path | str) -> None:
    """Refuse an output named ``*.copc.laz``: laspy cannot write COPC."""
    if is_copc(dst):
        raise OutputError(
            f"{dst}: cannot write COPC (the output would be plain LAZ under a COPC name); "
            f"name it {output_name(dst)}"
        )


def list_tiles(directory: Path | str) -> TileListing:
    """The LAS/LAZ/COPC files directly inside ``directory``, sorted by name, and the skips.

    Hidden entries (names starting with ``.``, such as temporaries) are ignored.
    """
    directory = Path(directory)
    try:
        entries = sorted(os.scandir(directory), key=lambda e: e.name)
    except FileNotFoundError:
        raise InputError(directory, "no such directory") from None
    except NotADirectoryError:
        raise InputError(directory, "not a directory") from None
    except OSError as exc:
        raise InputError(directory, f"cannot list the directory ({exc.strerror})") from None
    out = TileListing()
    for entry in entries:
        path = Path(directory, entry.name)
        why = _skip_reason(entry)
        if why is None:
            out.tiles.append(path)
        elif why:
            out.skipped.append((path, why))
    return out


def _skip_reason(entry: os.DirEntry) -> str | None:
    """None for a tile, "" for an entry ignored silently, else why a candidate is skipped."""
    if entry.name.startswith("."):
        log.debug("%s: hidden, ignored", entry.path)
        return ""
    try:
        st = os.stat(entry.path)
    except FileNotFoundError:
        return "broken symbolic link" if entry.is_symlink() else "vanished while listing"
    except OSError as exc:
        return f"cannot be inspected ({exc.strerror})"
    if stat.S_ISDIR(st.st_mode):
        return "a directory (not searched)"
    if tile_suffix(entry.name) is None:
        log.debug("%s: not a .las/.laz file, ignored", entry.path)
        return ""
    if not stat.S_ISREG(st.st_mode):
        return "not a regular file"
    if not os.access(entry.path, os.R_OK):
        return "not readable (permission denied)"
    return None
