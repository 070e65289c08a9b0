"""The manifest of an output folder: what each tile's run gave, so that a rerun resumes.

One JSON file per output folder (``.railseg-manifest.json``), rewritten atomically after every
tile. An entry is *current* when its run succeeded, its output still exists, and the input
(size, modification time), the settings hash and the model hash are what they were. A run
killed at any moment (SIGKILL included) leaves no partial output, because outputs are renamed
into place; a tile finished but not yet recorded is simply redone.
"""

from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import asdict, dataclass
from pathlib import Path

from railseg.io.atomic import atomic_path

log = logging.getLogger(__name__)
NAME = ".railseg-manifest.json"
VERSION = 1


@dataclass
class Entry:
    """One tile's last run."""

    input: str
    output: str
    size: int
    mtime_ns: int
    settings: str
    model: str
    status: str  # "done" or "failed"
    error: str = ""
    seconds: float = 0.0
    points: int = 0


def digest(text: str) -> str:
    """A short, stable hash of a settings dump or a model file's bytes."""
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class Manifest:
    """Entries by output file name, loaded from and saved to an output folder."""

    def __init__(self, folder: Path, entries: dict[str, Entry] | None = None) -> None:
        self.folder = Path(folder)
        self.entries = entries or {}

    @classmethod
    def load(cls, folder: Path | str) -> Manifest:
        """The folder's manifest; an unreadable one is set aside with a warning (all redone)."""
        folder = Path(folder)
        path = folder / NAME
        if not path.exists():
            return cls(folder)
        try:
            data = json.loads(path.read_text())
            entries = {k: Entry(**v) for k, v in data["tiles"].items()}
        except (OSError, ValueError, KeyError, TypeError) as exc:
            log.warning("%s: unreadable manifest (%s); every tile is redone", path, exc)
            return cls(folder)
        return cls(folder, entries)

    def current(self, src: Path, dst: Path, settings: str, model: str) -> bool:
        """Whether ``dst`` is up to date with ``src``, the settings and the model."""
        e = self.entries.get(dst.name)
        if e is None or e.status != "done" or not dst.is_file():
            return False
        try:
            st = src.stat()
        except OSError:
            return False
        same_input = e.input == str(src) and (e.size, e.mtime_ns) == (st.st_size, st.st_mtime_ns)
        return same_input and (e.settings, e.model) == (settings, model)

    def record(self, entry: Entry) -> None:
        """Add or replace a tile's entry and save the manifest atomically."""
        self.entries[Path(entry.output).name] = entry
        data = {"version": VERSION, "tiles": {k: asdict(v) for k, v in self.entries.items()}}
        with atomic_path(self.folder / NAME) as tmp:
            tmp.write_text(json.dumps(data, indent=1, sort_keys=True))
