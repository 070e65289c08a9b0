"""Atomic outputs: every filesystem failure is one line naming the path, nothing partial left;
recognisable temporaries, stale ones cleaned; modes honour the umask."""

from __future__ import annotations

import builtins
import errno
import os
import tempfile

import laspy
import lazrs
import numpy as np
import pytest
from lasfiles import make_las

from railseg.errors import InputError, OutputError
from railseg.io import las as L
from railseg.io.atomic import atomic_path, clean_stale_temps, is_temp_name

ROOT = os.geteuid() == 0 if hasattr(os, "geteuid") else False


@pytest.fixture
def tile(tmp_path):
    src = tmp_path / "in" / "t.laz"
    src.parent.mkdir()
    make_las(src, n=300)
    return L.read_tile(src)


def _one_line(exc: Exception, path) -> None:
    text = str(exc)
    assert str(path) in text and "\n" not in text


def _leftovers(folder):
    return [p.name for p in folder.iterdir() if is_temp_name(p.name)]


def _write(tile, dst):
    L.write_prediction(tile, dst, np.zeros(len(tile), np.uint8))


@pytest.mark.skipif(ROOT, reason="running as root: a read-only mode does not stop root writing")
def test_read_only_output_folder(tile, tmp_path):
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o555)
    try:
        with pytest.raises(OutputError, match="permission denied") as info:
            _write(tile, out / "o.laz")
    finally:
        out.chmod(0o755)
    _one_line(info.value, out / "o.laz")
    assert list(out.iterdir()) == []


def test_read_only_output_folder_simulated(tile, tmp_path, monkeypatch):
    def refuse(*a, **k):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    dst = tmp_path / "o.laz"
    with pytest.raises(OutputError, match="permission denied") as info:
        _write(tile, dst)
    _one_line(info.value, dst)
    assert not dst.exists()


@pytest.mark.parametrize(
    "error",
    [
        OSError(errno.ENOSPC, "No space left on device"),
        lazrs.LazrsError("IoError: No space left on device (os error 28)"),
    ],
    ids=["ENOSPC", "lazrs"],
)
@pytest.mark.parametrize("suffix", [".las", ".laz"])
def test_full_disk(tile, tmp_path, monkeypatch, error, suffix):
    def full(self, points):
        raise error

    monkeypatch.setattr(laspy.LasWriter, "write_points", full)
    dst = tmp_path / f"o{suffix}"
    with pytest.raises(OutputError, match="disk full") as info:
        _write(tile, dst)
    _one_line(info.value, dst)
    assert not dst.exists() and _leftovers(tmp_path) == []


def test_output_is_an_existing_folder(tile, tmp_path):
    (tmp_path / "o.laz").mkdir()
    with pytest.raises(OutputError, match="existing folder") as info:
        _write(tile, tmp_path / "o.laz")
    _one_line(info.value, tmp_path / "o.laz")
    assert _leftovers(tmp_path) == []


def test_output_folder_is_a_file(tile, tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError, match="is a file") as info:
        _write(tile, tmp_path / "f" / "o.laz")
    _one_line(info.value, tmp_path / "f" / "o.laz")


def test_output_folder_missing(tile, tmp_path):
    with pytest.raises(OutputError, match="does not exist"):
        _write(tile, tmp_path / "nope" / "o.laz")


def test_rename_failure_is_an_output_error(tile, tmp_path, monkeypatch):
    def busy(a, b):
        raise IsADirectoryError(errno.EISDIR, "Is a directory")

    monkeypatch.setattr(os, "replace", busy)
    with pytest.raises(OutputError, match="is a directory"):
        _write(tile, tmp_path / "o.laz")
    assert _leftovers(tmp_path) == [] and not (tmp_path / "o.laz").exists()


def test_input_vanished_before_a_streamed_write(tmp_path):
    src = tmp_path / "v.las"
    make_las(src, n=100)
    streamed = L.read_tile(src, keep_records=False)
    src.unlink()
    with pytest.raises(InputError, match="no such file") as info:
        _write(streamed, tmp_path / "o.las")
    _one_line(info.value, src)
    assert not (tmp_path / "o.las").exists() and _leftovers(tmp_path) == []


@pytest.mark.skipif(ROOT, reason="running as root: mode 000 does not stop root reading")
def test_unreadable_input(tmp_path):
    src = tmp_path / "u.las"
    make_las(src, n=50)
    src.chmod(0)
    try:
        with pytest.raises(InputError, match="permission denied"):
            L.read_tile(src)
    finally:
        src.chmod(0o644)


def test_unreadable_input_simulated(tmp_path, monkeypatch):
    src = tmp_path / "u.las"
    make_las(src, n=50)
    real = builtins.open

    def guarded(file, *a, **k):
        if os.fspath(file) == os.fspath(src):
            raise PermissionError(errno.EACCES, "Permission denied", os.fspath(file))
        return real(file, *a, **k)

    monkeypatch.setattr(builtins, "open", guarded)
    with pytest.raises(InputError, match="permission denied") as info:
        L.read_tile(src)
    _one_line(info.value, src)


@pytest.mark.parametrize("exc", [KeyboardInterrupt, SystemExit, RuntimeError])
def test_temp_removed_on_any_exception(tmp_path, exc):
    dst = tmp_path / "o.laz"
    with pytest.raises(exc), atomic_path(dst) as tmp:
        assert is_temp_name(tmp.name) and tmp.name.startswith(".o.laz.railseg-")
        tmp.write_bytes(b"partial")
        raise exc()
    assert list(tmp_path.iterdir()) == []


def test_a_signal_right_after_the_temp_is_made_leaves_nothing(tmp_path, monkeypatch):
    """SIGINT delivered the instant the temporary exists (the window a real interrupt hit in
    a directory run): it is held until the temporary is guarded, then raised and cleaned.
    Under pytest-xdist the process has other threads, which the signal itself may reach."""
    import signal

    from railseg.errors import Interrupted, signals_interrupt

    real = tempfile.mkstemp

    def mkstemp_then_signal(*args, **kwargs):
        out = real(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGINT)
        return out

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp_then_signal)
    dst = tmp_path / "out.json"
    with signals_interrupt(), pytest.raises(Interrupted):
        with atomic_path(dst) as tmp:
            tmp.write_text("{}")
            for _ in range(1000):  # the held signal must have been raised before this
                pass
    assert list(tmp_path.iterdir()) == []
    from railseg import errors

    assert not errors._pending and not errors._held  # nothing left to raise later
    with signals_interrupt():  # nothing is left held: the next interrupt is raised at once
        with pytest.raises(Interrupted):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):
                pass


def test_clean_stale_temps_leaves_live_writers(tmp_path):
    stale = tmp_path / ".a.laz.railseg-abc123.tmp"
    stale.write_bytes(b"left by a SIGKILL")
    other = tmp_path / ".a.laz.other.tmp"
    other.write_bytes(b"not ours")
    with atomic_path(tmp_path / "b.laz") as live:
        live.write_bytes(b"being written")
        assert clean_stale_temps(tmp_path) == [stale]
        assert live.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".a.laz.other.tmp", "b.laz"]
    assert clean_stale_temps(tmp_path / "missing") == []


@pytest.fixture
def umask():
    def set_mask(mask: int) -> None:
        os.umask(mask)

    old = os.umask(0o022)
    yield set_mask
    os.umask(old)


@pytest.mark.parametrize("mask", [0o022, 0o027, 0o077])
def test_new_output_honours_the_umask(tile, tmp_path, umask, mask):
    umask(mask)
    _write(tile, tmp_path / "o.laz")
    assert (tmp_path / "o.laz").stat().st_mode & 0o777 == 0o666 & ~mask


def test_replaced_output_keeps_its_mode(tile, tmp_path, umask):
    umask(0o077)
    dst = tmp_path / "o.laz"
    dst.write_bytes(b"old")
    dst.chmod(0o664)
    _write(tile, dst)
    assert dst.stat().st_mode & 0o777 == 0o664
    assert len(laspy.read(dst).points) == len(tile)
