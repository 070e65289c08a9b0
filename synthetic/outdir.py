"""Output folders of the generators: never mix two runs in one folder.

Each generator owns the names it writes (:data:`ALS_OUTPUTS`, :data:`TRIP_OUTPUTS`). Into a
folder that holds anything, a generator refuses to write unless told to overwrite, and then it
first removes what it owns there, and nothing else: an old seed's ``tile_001`` cannot survive
beside a new ``tile_000``, nor ten old scans beside five new lines of ``times.txt``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from railseg.errors import OutputError, os_problem


@dataclass(frozen=True)
class Outputs:
    """What a generator writes: file names (regular expressions) and folders with their files."""

    what: str  # "ALS tiles", in messages
    files: tuple[str, ...]
    folders: dict[str, str] = field(default_factory=dict)  # folder -> file-name pattern inside

    def owns(self, name: str) -> bool:
        return any(re.fullmatch(p, name) for p in self.files)


ALS_OUTPUTS = Outputs("ALS tiles", (r"tile_\d{3,}(_input)?\.(laz|las|json)",))
TRIP_OUTPUTS = Outputs(
    "trip",
    (
        r"times\.txt",
        r"poses\.txt",
        r"poses_tum\.txt",
        r"gnss\.csv",
        r"map\.osm",
        r"frame\.json",
        r"trip\.json",
    ),
    {"velodyne": r"\d{6}\.bin", "labels": r"\d{6}\.label"},
)


def prepare_outdir(outdir: Path | str, outputs: Outputs, overwrite: bool | None) -> Path:
    """Make ``outdir`` ready for a run and return it.

    ``overwrite=None``: write into it as it is (same names are replaced, others kept; the
    Python default, for tests and benchmarks). ``False``: refuse a folder that holds anything.
    ``True``: first remove the files and folders that ``outputs`` owns there.
    """
    outdir = Path(outdir)
    if outdir.exists() and not outdir.is_dir():
        raise OutputError(f"{outdir}: exists and is not a folder")
    if outdir.is_dir() and overwrite is not None:
        entries = sorted(outdir.iterdir())
        if entries and not overwrite:
            raise OutputError(
                f"{outdir}: the folder is not empty ({len(entries)} entries); choose an empty "
                f"folder, or pass --overwrite (overwrite=True) to replace the {outputs.what} there"
            )
        if overwrite:
            _clear(outdir, outputs)
    try:
        outdir.mkdir(parents=True, exist_ok=True)
        for sub in outputs.folders:
            (outdir / sub).mkdir(exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{outdir}: cannot create the folder: {os_problem(exc)}") from None
    return outdir


def _clear(outdir: Path, outputs: Outputs) -> None:
    """Remove what ``outputs`` owns in ``outdir`` (folders only when nothing else is left)."""
    try:
        for p in outdir.iterdir():
            if p.is_file() and outputs.owns(p.name):
                p.unlink()
        for sub, pattern in outputs.folders.items():
            d = outdir / sub
            if not d.is_dir():
                continue
            for p in d.iterdir():
                if p.is_file() and re.fullmatch(pattern, p.name):
                    p.unlink()
            if not any(d.iterdir()):
                d.rmdir()
    except OSError as exc:
        raise OutputError(f"{outdir}: cannot clear the old outputs: {os_problem(exc)}") from None
