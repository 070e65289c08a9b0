"""The manifest of an output folder: what each tile's run gave, so that a rerun resumes.

One JSON file per output folder (``.railseg-manifest.json``), rewritten atomically after every
tile as long as saving takes at most :data:`SAVE_SHARE` of the run's time: with thousands of
entries a save takes tens of milliseconds, and the entries of tiles that finish sooner wait for
the next save (:meth:`Manifest.flush` writes what is left at the end of the run). An entry is
*current* when its run succeeded, its output still exists, and the input (size, modification
time), the settings hash and the model hash are what they were. A run killed at any moment
(SIGKILL included) leaves no partial output, because outputs are renamed into place; a tile
finished but not yet recorded is simply redone.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from railseg.errors import RailsegError
from railseg.io.atomic import atomic_path

log = logging.getLogger(__name__)
NAME = ".railseg-manifest.json"
VERSION = 1
SAVE_SHARE = 0.05  # the most of the run's time that rewriting the manifest may take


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
    # network runs: the agreement with the classical teacher per railway class
    # (railseg.agreement), the classes that took the teacher's labels (auto) and the share of
    # points whose label auto took from the teacher
    agreement: dict | None = None
    fallback: list | None = None
    from_rules: float | None = None


def digest(text: str) -> str:
    """A short, stable hash of a settings dump."""
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def file_digest(path: Path) -> str:
    """A short, stable hash of a file's bytes (a model: replaced by another, tiles rerun)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()[:16]


class Manifest:
    """Entries by output file name, loaded from and saved to an output folder."""

    def __init__(self, folder: Path, entries: dict[str, Entry] | None = None) -> None:
        self.folder = Path(folder)
        self.entries = entries or {}
        self._text: dict[str, str] = {}  # each entry's JSON, made once
        self._due = 0.0  # perf_counter time from which the next save may run
        self.pending = 0  # entries recorded since the last save
        self.unsaved = False  # a save failed (said once)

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
        """Add or replace a tile's entry; save the manifest atomically unless the last save
        was too recent (see :data:`SAVE_SHARE`; :meth:`flush` saves what is pending)."""
        name = Path(entry.output).name
        self.entries[name] = entry
        self._text.pop(name, None)
        self.pending += 1
        if time.perf_counter() >= self._due:
            self.save()

    def record_or_warn(self, entry: Entry, warn: Callable[[str], None]) -> None:
        """:meth:`record`; a manifest that cannot be saved is said once through ``warn``
        (the outputs are whole; only the resume is lost)."""
        try:
            self.record(entry)
        except RailsegError as exc:
            self._unsaved(exc, warn)

    def flush_or_warn(self, warn: Callable[[str], None]) -> None:
        """:meth:`flush`, a failure said as :meth:`record_or_warn` says it."""
        try:
            self.flush()
        except RailsegError as exc:
            self._unsaved(exc, warn)

    def _unsaved(self, exc: RailsegError, warn: Callable[[str], None]) -> None:
        if not self.unsaved:
            self.unsaved = True
            warn(f"manifest not saved ({exc}); a rerun redoes tiles")

    def flush(self) -> None:
        """Save the entries recorded since the last save, if any."""
        if self.pending:
            self.save()

    def save(self) -> None:
        """Write every entry, atomically (one line per entry, sorted by output name)."""
        t0 = time.perf_counter()
        lines = []
        for name in sorted(self.entries):
            text = self._text.get(name)
            if text is None:
                text = self._text[name] = json.dumps(asdict(self.entries[name]), sort_keys=True)
            lines.append(f"  {json.dumps(name)}: {text}")
        body = ",\n".join(lines)
        with atomic_path(self.folder / NAME) as tmp:
            tmp.write_text(f'{{"tiles": {{\n{body}\n }},\n "version": {VERSION}}}\n')
        self.pending = 0
        took = time.perf_counter() - t0
        self._due = t0 + took / SAVE_SHARE
