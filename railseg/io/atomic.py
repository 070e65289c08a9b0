"""Atomic writes: a temporary file beside the target, then a rename; nothing partial is left.

Temporaries are named ``.{target name}.railseg-XXXXXXXX.tmp`` and hold an ``flock`` while they
are written, so :func:`clean_stale_temps` can tell the leftovers of a killed run from the
temporaries of a run still going. Every filesystem failure becomes one
:class:`~railseg.errors.OutputError` line naming the path and the cause.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from railseg.errors import OutputError, interrupts_held

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no locks, stale temps are still matched
    fcntl = None

TEMP_MARK = ".railseg-"
TEMP_SUFFIX = ".tmp"
_TEMP_RE = re.compile(r"^\..+\.railseg-[A-Za-z0-9_]+\.tmp$")


def is_temp_name(name: str) -> bool:
    """Whether ``name`` is one of this package's temporary file names."""
    return bool(_TEMP_RE.match(name))


def same_file(a: Path | str, b: Path | str) -> bool:
    """Whether two paths name one file or folder (links resolved; hard links and bind mounts
    by their inode)."""
    a, b = Path(a), Path(b)
    if a.resolve() == b.resolve():
        return True
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_not_same(src: Path | None, dst: Path) -> None:
    """Refuse to overwrite an input file with an output."""
    if src is not None and same_file(src, dst):
        raise OutputError(f"{dst}: output path is the input file; refusing to overwrite the input")


def reason(exc: BaseException) -> str:
    """A short cause for a filesystem or encoder failure (``disk full``, ``permission denied``)."""
    if isinstance(exc, OSError):
        if exc.errno in (errno.ENOSPC, errno.EDQUOT):
            return "disk full (no space left on device)"
        if exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
            return "permission denied" if exc.errno != errno.EROFS else "read-only file system"
        return (exc.strerror or str(exc) or type(exc).__name__).strip().lower()
    text = str(exc).strip().splitlines()
    msg = text[0] if text else type(exc).__name__
    if "no space" in msg.lower() or "os error 28" in msg.lower():
        return "disk full (no space left on device)"
    return msg


def check_output_path(dst: Path | str) -> Path:
    """Check before any work that ``dst`` can be written: its folder exists, it is no folder."""
    dst = Path(dst)
    parent = dst.parent
    if not parent.exists():
        raise OutputError(f"{dst}: output folder {parent} does not exist")
    if not parent.is_dir():
        raise OutputError(f"{dst}: output folder {parent} is a file, not a folder")
    if dst.is_dir():
        raise OutputError(f"{dst}: output path is an existing folder")
    return dst


def umask() -> int:
    """This process's umask (read without changing it where /proc tells it)."""
    with contextlib.suppress(OSError, ValueError):
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    mask = os.umask(0o022)  # no /proc: read it the racy way
    os.umask(mask)
    return mask


def _final_mode(dst: Path) -> int:
    """The mode of the file being replaced, or what a new file gets under the umask."""
    try:
        return stat.S_IMODE(os.stat(dst).st_mode)
    except OSError:
        return 0o666 & ~umask()


def _is_encoder_io_error(exc: BaseException) -> bool:
    """A LAZ encoder's I/O failure (``lazrs.LazrsError: IoError ...``), raw or wrapped by laspy."""
    for e in (exc, exc.__cause__, exc.__context__):
        if e is not None and type(e).__module__.split(".")[0] == "lazrs":
            return True
    return False


def _unlock(fd: int | None) -> None:
    if fd is not None:
        with contextlib.suppress(OSError):
            os.close(fd)


@contextlib.contextmanager
def atomic_path(dst: Path | str) -> Iterator[Path]:
    """Yield a temporary path in ``dst``'s folder; rename it onto ``dst`` only on success.

    The temporary is removed on any exception, KeyboardInterrupt and SystemExit included.
    Interrupts are held while it is created (:func:`railseg.errors.interrupts_held`), so
    none lands between its creation and the code that removes it. An ``OSError`` (or LAZ
    encoder error) from the body becomes an :class:`OutputError`; the final file gets the
    mode of the file it replaces, or ``0o666 & ~umask`` when new.
    """
    dst = check_output_path(dst)
    tmp_path: Path | None = None
    lock: int | None = None
    try:
        with interrupts_held():  # one that came meanwhile is raised here, inside the guard
            try:
                fd, tmp = tempfile.mkstemp(
                    prefix=f".{dst.name}{TEMP_MARK}", suffix=TEMP_SUFFIX, dir=dst.parent
                )
            except OSError as exc:
                raise OutputError(f"{dst}: cannot write in {dst.parent}: {reason(exc)}") from None
            tmp_path, lock = Path(tmp), fd
            if fcntl is not None:
                with contextlib.suppress(OSError):
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        try:
            yield tmp_path
            mode = _final_mode(dst)
            os.chmod(tmp_path, mode)
            os.replace(tmp_path, dst)
        except OutputError:
            raise
        except OSError as exc:
            raise OutputError(f"{dst}: cannot write: {reason(exc)}") from None
        except Exception as exc:
            if not _is_encoder_io_error(exc):
                raise
            raise OutputError(f"{dst}: cannot write: {reason(exc)}") from None
    except BaseException:
        if tmp_path is not None:
            tmp_path.unlink(missing_ok=True)
        raise
    finally:
        _unlock(lock)


def clean_stale_temps(directory: Path | str) -> list[Path]:
    """Remove the temporaries that killed runs left in ``directory``; return what was removed.

    A temporary still locked by a live writer is left alone. Only names of this package's
    pattern (``.{name}.railseg-XXXXXXXX.tmp``) are touched; a folder that cannot be listed
    gives an empty list.
    """
    directory = Path(directory)
    removed: list[Path] = []
    try:
        entries = sorted(directory.iterdir())
    except OSError:
        return removed
    for path in entries:
        if is_temp_name(path.name) and not path.is_symlink() and path.is_file():
            if _remove_unlocked(path):
                removed.append(path)
    return removed


@contextlib.contextmanager
def no_live_writer(path: Path) -> Iterator[bool]:
    """Whether no live writer holds the lock of ``path`` (a temporary file, or a temporary
    folder's lock file); while the body runs, this process holds it, so the leftover can be
    removed without racing a writer that starts meanwhile."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        yield not path.exists()  # no lock file: nothing is writing there
        return
    try:
        if fcntl is not None:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        free = True
    except OSError:
        free = False
    try:
        yield free
    finally:
        os.close(fd)


def _remove_unlocked(path: Path) -> bool:
    """Unlink ``path`` while holding its lock, unless a live writer holds it."""
    if not path.exists():
        return False
    with no_live_writer(path) as free:
        if not free:
            return False
        try:
            path.unlink()
        except OSError:
            return False
    return True
