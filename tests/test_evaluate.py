"""railseg.evaluate: pairing and checks that cannot be fooled, report, markdown, table."""

from __future__ import annotations

from pathlib import Path

import laspy
import numpy as np
import pytest
from rich.console import Console

from railseg import classes
from railseg.errors import InputError, OutputError
from railseg.evaluate import (
    evaluate_pairs,
    pair_tiles,
    read_pair,
    render_table,
    report,
    tile_key,
)
from railseg.io import las as L
from railseg.io.atomic import is_temp_name
from railseg.io.paths import output_name

COPC = Path(__file__).resolve().parent / "data" / "simple.copc.laz"


def _las(path, codes, *, xyz=None, scale=0.001, offset=None, point_format=6):
    n = len(codes)
    if xyz is None:
        xyz = np.column_stack([np.arange(n), np.arange(n) % 7, np.zeros(n)]) + 1000.0
    header = laspy.LasHeader(point_format=point_format, version="1.4")
    header.scales = np.full(3, scale)
    header.offsets = np.floor(xyz.min(0)) if offset is None else np.asarray(offset)
    las = laspy.LasData(header)
    las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    las.classification = np.asarray(codes, np.uint8)
    las.write(path)
    return xyz


@pytest.fixture
def dirs(tmp_path):
    p, t = tmp_path / "p", tmp_path / "t"
    p.mkdir()
    t.mkdir()
    return p, t


def test_key():
    assert tile_key(Path("tile_000_input.LAZ")) == "tile_000"
    assert tile_key(Path("tile_000.copc.laz")) == "tile_000"
    assert tile_key(Path("a_pred.las")) == "a"


def test_prediction_without_truth_is_refused_unless_allowed(dirs, tmp_path):
    p, t = dirs
    for k in range(3):
        _las(p / f"tile_00{k}_input.laz", [10, 2, 2])
    _las(t / "tile_000.laz", [10, 2, 2])
    _las(t / "tile_009.laz", [10, 2, 2])
    (t / "old").mkdir()
    with pytest.raises(InputError, match=r"2 prediction\(s\) without truth") as info:
        pair_tiles(p, t)
    msg = str(info.value)
    assert "tile_001_input.laz" in msg and "tile_009.laz" in msg and "\n" not in msg
    ev = report(p, t, tmp_path / "iou.md", allow_missing=True)
    assert [name for name, _ in ev.tiles] == ["tile_000"]
    assert len(ev.no_truth) == 2 and len(ev.no_prediction) == 1 and ev.missing == 3
    assert ev.skipped == [(t / "old", "a directory (not searched)")]
    text = (tmp_path / "iou.md").read_text()
    assert "| tile_000 |" in text and "2 prediction(s) without truth, 1 truth" in text
    assert not [n for n in tmp_path.iterdir() if is_temp_name(n.name)]


def test_truth_without_prediction_is_refused(dirs):
    p, t = dirs
    _las(p / "a.laz", [10])
    _las(t / "a.laz", [10])
    _las(t / "b.laz", [10])
    with pytest.raises(InputError, match=r"1 truth tile\(s\) without prediction: b.laz"):
        pair_tiles(p, t)


def test_duplicate_keys_are_refused_naming_both(dirs):
    p, t = dirs
    _las(p / "tile_000.laz", [10])
    _las(p / "tile_000_input.laz", [10])
    _las(t / "tile_000.laz", [10])
    with pytest.raises(InputError, match="tile_000.laz and tile_000_input.laz"):
        pair_tiles(p, t)
    (p / "tile_000.laz").unlink()
    _las(t / "tile_000.las", [10])  # two truths of one tile
    with pytest.raises(InputError, match="tile_000.las and tile_000.laz"):
        pair_tiles(p, t)


def test_inputs_in_the_truth_folder_are_not_truth(dirs):
    p, t = dirs
    _las(t / "tile_000.laz", [10, 10, 14, 0, 2])
    _las(t / "tile_000_input.laz", [1, 1, 1, 1, 1])
    _las(p / "tile_000_input.las", [10, 2, 14, 10, 2])
    ev = evaluate_pairs(pair_tiles(p, t))
    assert ev.pooled[classes.RAIL] == pytest.approx(1 / 2) and ev.points == 5


def test_different_point_count(tmp_path):
    _las(tmp_path / "a.laz", [10, 2])
    _las(tmp_path / "b.laz", [10, 2, 2])
    with pytest.raises(InputError, match="2 points but truth"):
        read_pair(tmp_path / "a.laz", tmp_path / "b.laz")


@pytest.mark.parametrize("same_grid", [True, False], ids=["raw", "scaled"])
def test_points_in_another_order_are_refused(tmp_path, same_grid):
    xyz = _las(tmp_path / "t.laz", np.full(500, 2))
    order = np.arange(500)
    order[[100, 101]] = [101, 100]
    kwargs = {} if same_grid else {"scale": 0.0005, "offset": [990.0, 990.0, -1.0]}
    _las(tmp_path / "p.laz", np.full(500, 2), xyz=xyz[order], **kwargs)
    with pytest.raises(InputError, match="point 100 is at .* another order") as info:
        read_pair(tmp_path / "p.laz", tmp_path / "t.laz", chunk_size=64)
    assert "\n" not in str(info.value)


def test_other_scales_and_formats_within_a_millimetre_pass(tmp_path):
    xyz = _las(tmp_path / "t.laz", np.full(300, 2))
    _las(tmp_path / "p.las", np.full(300, 10), xyz=xyz + 0.0004, scale=0.0001, point_format=3)
    pc, tc = read_pair(tmp_path / "p.las", tmp_path / "t.laz", chunk_size=77)
    assert (pc == 10).all() and (tc == 2).all()
    _las(tmp_path / "q.las", np.full(300, 10), xyz=xyz + [0, 0.003, 0], scale=0.0001)
    with pytest.raises(InputError, match="moved"):
        read_pair(tmp_path / "q.las", tmp_path / "t.laz")


def test_copc_truth_pairs_with_its_prediction(dirs):
    p, t = dirs
    (t / COPC.name).write_bytes(COPC.read_bytes())
    tile = L.read_tile(t / COPC.name)
    idx = np.where(tile.classification == 2, classes.RAIL, classes.OTHER).astype(np.uint8)
    L.write_prediction(tile, p / output_name(COPC), idx)
    ev = report(p, t)
    assert ev.tiles[0][0] == "simple" and ev.points == 1065


def test_markdown_into_a_missing_folder_fails_before_reading(tmp_path, monkeypatch):
    _las(tmp_path / "a.laz", [10, 2])

    def never(*a, **k):
        raise AssertionError("read before the output was checked")

    monkeypatch.setattr("railseg.evaluate.pair_tiles", never)
    with pytest.raises(OutputError, match="does not exist") as info:
        report(tmp_path / "a.laz", tmp_path / "a.laz", tmp_path / "nope" / "iou.md")
    assert "\n" not in str(info.value)
    with pytest.raises(OutputError, match="input"):
        report(tmp_path / "a.laz", tmp_path / "a.laz", tmp_path / "a.laz")


def test_table_and_markdown(tmp_path):
    _las(tmp_path / "a.laz", [10, 2, 14])
    ev = report(tmp_path / "a.laz", tmp_path / "a.laz", tmp_path / "iou.md")
    console = Console(record=True, width=120)
    console.print(render_table(ev, "IoU"))
    out = console.export_text()
    assert "pooled" in out and "1.000" in out
    assert "| a | 1.000 | 1.000 |" in (tmp_path / "iou.md").read_text()
