"""The trip commands of ``railseg``: build-landmarks (and bad input as one line)."""

from __future__ import annotations

import pytest

from railseg.cli import main


def _run(args: list) -> int:
    try:
        main([str(a) for a in args])
    except SystemExit as exc:
        return exc.code
    return 0


@pytest.fixture(scope="module")
def trip(tmp_path_factory):
    from synthetic.trip import generate_trip

    out = tmp_path_factory.mktemp("trip")
    return generate_trip(out, seed=31, duration=1.5, progress=False, columns=512)


def test_build_landmarks_writes_a_map_and_compares_it(trip, tmp_path, capsys):
    out = tmp_path / "poles.osm"
    assert _run(["build-landmarks", trip, out]) == 0
    text = capsys.readouterr().out
    assert out.is_file() and "power" in out.read_text()
    assert "poles mapped" in text and "matched / missing / spurious" in text


def test_build_landmarks_bad_input(trip, tmp_path, capsys):
    assert _run(["build-landmarks", trip, tmp_path / "p.csv", "--source", "radar"]) == 2
    assert _run(["build-landmarks", tmp_path / "nothing", tmp_path / "p.csv"]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 2 and all(ln.startswith("error:") for ln in err)
