"""railseg.io.paths: which entries of a folder are tiles, why others are skipped, output names."""

from __future__ import annotations

import logging
import os
from pathlib import Path

import pytest

from railseg.errors import InputError, OutputError
from railseg.io.paths import check_output_name, list_tiles, output_name, tile_stem


def test_listing_takes_tiles_sorted_and_names_every_skip(tmp_path, caplog):
    for name in ("b.laz", "a.LAS", "c.copc.laz", "D.LAZ", "notes.txt", ".hidden.laz"):
        (tmp_path / name).write_bytes(b"x")
    (tmp_path / "sub").mkdir()
    (tmp_path / "dir.laz").mkdir()
    (tmp_path / "gone.laz").symlink_to(tmp_path / "missing.laz")
    (tmp_path / "link.las").symlink_to(tmp_path / "a.LAS")
    os.mkfifo(tmp_path / "pipe.las")
    with caplog.at_level(logging.DEBUG, logger="railseg.io.paths"):
        listing = list_tiles(tmp_path)
    names = [p.name for p in listing.tiles]
    assert names == ["D.LAZ", "a.LAS", "b.laz", "c.copc.laz", "link.las"]
    skipped = {p.name: why for p, why in listing.skipped}
    assert skipped == {
        "dir.laz": "a directory (not searched)",
        "gone.laz": "broken symbolic link",
        "pipe.las": "not a regular file",
        "sub": "a directory (not searched)",
    }
    assert "notes.txt" in caplog.text  # other files: debug level only


def test_unreadable_tile_is_skipped(tmp_path, monkeypatch):
    (tmp_path / "a.las").write_bytes(b"x")
    (tmp_path / "b.las").write_bytes(b"x")
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, m: Path(p).name != "b.las" and real(p, m))
    listing = list_tiles(tmp_path)
    assert listing.tiles == [tmp_path / "a.las"]
    assert listing.skipped == [(tmp_path / "b.las", "not readable (permission denied)")]


def test_listing_a_missing_path_or_a_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="no such directory"):
        list_tiles(tmp_path / "nope")
    (tmp_path / "f.las").write_bytes(b"x")
    with pytest.raises(InputError, match="not a directory"):
        list_tiles(tmp_path / "f.las")


@pytest.mark.parametrize(
    "src, out",
    [
        ("tile.copc.laz", "tile.laz"),
        ("Tile.COPC.LAZ", "Tile.laz"),
        ("tile.laz", "tile.laz"),
        ("tile.LAS", "tile.LAS"),
        ("a.b.las", "a.b.las"),
    ],
)
def test_output_name(src, out):
    assert output_name(Path("/x") / src) == out


def test_tile_stem():
    assert tile_stem("t_000.copc.laz") == "t_000"
    assert tile_stem("t_000_input.LAZ") == "t_000_input"


def test_copc_output_names_are_refused():
    check_output_name(Path("a.laz"))
    with pytest.raises(OutputError, match="a.laz"):
        check_output_name(Path("/o/a.copc.laz"))
