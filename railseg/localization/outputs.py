"""Where a command on a trip may write, and a replay's outputs written all at once or not at all.

:func:`check_apart` refuses, before any input is read, an output that equals or lies inside
an input the command reads (the trip's ``velodyne/`` and ``labels/``, its files, the map, the
model; :func:`railseg.io.atomic_dir.check_outside`) or that is the trip folder itself; a new
folder inside the trip (``TRIP/result``) is fine. :func:`publish` writes a replay's files into
a temporary folder beside ``--out`` and moves them into place at the end
(:func:`railseg.io.atomic_dir.atomic_folder`): a failure or an interrupt before the move leaves
nothing that the run made, one during the move is held until every file is in place.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

from railseg.errors import Interrupted, OutputError
from railseg.io.atomic_dir import atomic_folder, check_outside
from railseg.scans.labels import trip_inputs

__all__ = ["check_apart", "check_out_folder", "publish", "trip_inputs"]


def check_apart(outputs: Iterable[Path], inputs: Iterable[Path], root: Path | None = None) -> None:
    """OutputError when an output equals or lies inside an input, or equals ``root`` (the trip
    folder, read as a whole); compared as resolved paths, before anything is read."""
    inputs = list(inputs)
    for out in outputs:
        check_outside(out, inputs, root=root)


def check_out_folder(out: Path, names: Iterable[str]) -> None:
    """OutputError before any work when ``out`` is a file, or one of its ``names`` a folder."""
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: the output folder is a file")
    for n in names:
        if (out / n).is_dir():
            raise OutputError(f"{out / n}: an output is an existing folder")


def publish(out: Path, write: Callable[[Path], None]) -> Interrupted | None:
    """``write(folder)`` writes the outputs into a temporary folder; they then replace those
    of ``out`` all at once. An interrupt that came while they were moved is returned once every
    file is in place; one before that is raised, and nothing of the run is left."""
    try:
        with atomic_folder(out) as tmp:
            write(tmp)
    except Interrupted as exc:
        if getattr(exc, "after_commit", False):
            return exc
        raise
    return None
