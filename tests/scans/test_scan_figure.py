"""``railseg segment-scans --figures DIR``: one PNG per N scans, drawn from the labels written;
each panel's points per class and circled poles match the labels; bad options refused."""

from __future__ import annotations

import contextlib
import io
import math
from pathlib import Path

import numpy as np
import pytest
from cliruns import run_cli

from railseg import classes
from railseg.errors import InputError
from railseg.scans import figure
from railseg.scans.figure import OTHER_MAX, chosen, draw_figure, scan_figures, write_figures

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def trip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from synthetic.trip import generate_trip

    out = tmp_path_factory.mktemp("figtrip")
    return generate_trip(out, seed=3, duration=1.0, progress=False, columns=512)


@pytest.fixture(scope="module")
def labelled(trip: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, str]:
    """The trip's labels (``--method net``), its figures, one per 4 scans, and what was said."""
    base = tmp_path_factory.mktemp("figout")
    lab, figs = base / "lab", base / "figs"
    args = ["segment-scans", trip, lab, "--method", "net", "--figures", figs]
    with contextlib.redirect_stderr(io.StringIO()) as said:
        assert run_cli([*args, "--figure-every", "4"]) == 0
    return lab, figs, said.getvalue()


def _scans(trip: Path) -> list[str]:
    return sorted(p.stem for p in (trip / "velodyne").glob("*.bin"))


def _expected(pts: np.ndarray, lab: np.ndarray) -> tuple[dict[str, int], tuple, tuple]:
    """Points in view per class ("other" capped), pole ids, ids with their centre in view."""
    x, y = pts[:, 0], pts[:, 1]
    view = (x >= -figure.BEHIND) & (x <= figure.AHEAD) & (np.abs(y) <= figure.SIDE)
    idx = classes.codes_to_indices(lab & 0xFFFF)
    drawn = {c.name: int((view & (idx == c.index)).sum()) for c in classes.CLASSES}
    drawn["other"] = min(drawn["other"], OTHER_MAX)
    inst = lab >> 16
    ids = tuple(int(i) for i in np.unique(inst[inst > 0]))
    marked = []
    for i in ids:
        cx, cy = pts[inst == i, :2].astype(np.float64).mean(axis=0)
        if -figure.BEHIND <= cx <= figure.AHEAD and abs(cy) <= figure.SIDE:
            marked.append(i)
    return drawn, ids, tuple(marked)


def test_one_png_per_four_scans_with_the_labels_drawn(trip, labelled, tmp_path):
    lab, figs, said = labelled
    assert f"3 figure(s), one per 4 scans, in {figs}" in said
    stems = _scans(trip)
    names = sorted(p.name for p in figs.iterdir())
    groups = [stems[k : k + 4] for k in range(0, len(stems), 4)]
    assert len(names) == math.ceil(len(stems) / 4) == len(groups)
    assert names == [f"scans_{g[0]}-{g[-1]}.png" for g in groups]
    assert all((figs / n).read_bytes().startswith(PNG) for n in names)
    # the same figures again, from the label files: the data each panel shows
    again = scan_figures(trip, lab, tmp_path / "again", every=4)
    assert [f.path.name for f in again] == names
    for f in again:  # deterministic: the command's bytes
        assert f.path.read_bytes() == (figs / f.path.name).read_bytes()
    poles = 0
    for f, group in zip(again, groups, strict=True):
        assert (f.first, f.last) == (group[0], group[-1])
        assert [p.scan for p in f.panels] == [group[k] for k in chosen(len(group))]
        for p in f.panels:
            pts = np.fromfile(trip / "velodyne" / f"{p.scan}.bin", np.float32).reshape(-1, 4)
            want = np.fromfile(lab / f"{p.scan}.label", np.uint32)
            assert (p.drawn, p.poles, p.marked) == _expected(pts, want)
            poles += len(p.marked)
    assert poles > 0  # the trip has poles in view


def test_panels_are_chosen_evenly_first_and_last_included():
    assert chosen(4) == [0, 1, 2, 3]
    assert chosen(50) == [0, 10, 20, 29, 39, 49]
    assert chosen(7, 6)[0] == 0 and chosen(7, 6)[-1] == 6 and len(chosen(7, 6)) == 6
    assert chosen(1) == [0]


def test_a_panel_thins_other_counts_in_view_and_circles_poles_in_view(tmp_path):
    rng = np.random.default_rng(0)
    other = np.column_stack([rng.uniform(0, 70, 5000), rng.uniform(-25, 25, 5000)])
    rail = np.column_stack([np.linspace(5, 60, 100), np.zeros(100)])
    far_rail = np.column_stack([np.full(50, 100.0), np.zeros(50)])  # beyond 80 m ahead
    pole = np.column_stack([np.full(30, 20.0), np.full(30, 5.0)])
    behind = np.column_stack([np.full(20, -40.0), np.full(20, 3.0)])  # out of view
    xy = np.vstack([other, rail, far_rail, pole, behind])
    pts = np.column_stack([xy, np.zeros(len(xy)), np.ones(len(xy))]).astype(np.float32)
    code = np.repeat([1, 10, 10, 15, 15], [5000, 100, 50, 30, 20]).astype(np.uint32)
    inst = np.repeat([0, 0, 0, 7, 9], [5000, 100, 50, 30, 20]).astype(np.uint32)
    path = tmp_path / "one.png"
    (panel,) = draw_figure(path, [("000000", pts, code | inst << 16)], "one scan")
    assert path.read_bytes().startswith(PNG)
    assert panel.drawn == {
        "other": OTHER_MAX,
        "rail": 100,
        "catenary_wire": 0,
        "contact_wire": 0,
        "mast": 30,
    }
    assert panel.poles == (7, 9) and panel.marked == (7,)


def test_figure_every_zero_is_one_line_and_exit_2(trip, tmp_path, capsys):
    out = tmp_path / "lab"
    args = ["segment-scans", trip, out, "--figures", tmp_path / "f", "--figure-every", "0"]
    assert run_cli(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--figure-every" in err
    assert not out.exists() and not (tmp_path / "f").exists()


@pytest.mark.parametrize("where", ["velodyne", "labels/figs", ".", "times.txt"])
def test_a_figure_folder_inside_the_trip_is_refused(trip, tmp_path, capsys, where):
    before = sorted(p.relative_to(trip) for p in trip.rglob("*"))
    out = tmp_path / "lab"
    args = ["segment-scans", trip, out, "--method", "classical", "--figures", trip / where]
    assert run_cli(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "figure folder" in err
    assert not out.exists()  # refused before a scan was labelled
    assert sorted(p.relative_to(trip) for p in trip.rglob("*")) == before


def test_a_label_file_that_does_not_fit_its_scan_writes_no_figure(trip, labelled, tmp_path):
    lab = tmp_path / "lab"
    lab.mkdir()
    for p in labelled[0].iterdir():
        (lab / p.name).write_bytes(p.read_bytes())
    (lab / f"{_scans(trip)[0]}.label").write_bytes(b"\0" * 8)
    with pytest.raises(InputError, match="2 labels for the .* no figure written"):
        write_figures(trip, lab, tmp_path / "figs", 4, "the labels are written")
    assert not (tmp_path / "figs").exists()
