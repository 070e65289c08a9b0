"""Atomic writes: a temporary file beside the target, then a rename."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from railseg.errors import OutputError


def check_not_same(src: Path | None, dst: Path) -> None:
    """Refuse to overwrite an input file with an output."""
    if src is None:
        return
    src, dst = Path(src), Path(dst)
    same = src.resolve() == dst.resolve()
    if not same and src.exists() and dst.exists():
        same = os.path.samefile(src, dst)
    if same:
        raise OutputError(f"{dst}: output path is the input file; refusing to overwrite the input")


@contextlib.contextmanager
def atomic_path(dst: Path | str) -> Iterator[Path]:
    """Yield a temporary path in ``dst``'s folder; rename it onto ``dst`` only on success."""
    dst = Path(dst)
    if not dst.parent.exists():
        raise OutputError(f"{dst}: output folder {dst.parent} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{dst.name}.", suffix=".tmp", dir=dst.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, dst)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
