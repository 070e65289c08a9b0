"""``railseg segment-scans --method net`` with the pole verifier and the portal merge."""

from __future__ import annotations

import numpy as np
import pytest
from cliruns import run_cli


@pytest.fixture(scope="module")
def trip(tmp_path_factory):
    from synthetic.trip import generate_trip

    out = tmp_path_factory.mktemp("trip")
    return generate_trip(out, seed=7790, duration=0.3, progress=False, columns=512)


def _labels(folder) -> list[np.ndarray]:
    return [np.fromfile(p, np.uint32) for p in sorted(folder.glob("*.label"))]


def test_the_verifier_is_on_by_default_and_a_config_turns_it_off(trip, tmp_path, capsys):
    on, off, cfg_off = tmp_path / "on", tmp_path / "off", tmp_path / "cfg_off"
    assert run_cli(["segment-scans", trip, on, "--method", "net"]) == 0
    assert run_cli(["segment-scans", trip, off, "--method", "net", "--no-verify-poles",
                    "--no-merge-portals"]) == 0  # fmt: skip
    cfg = tmp_path / "c.yaml"
    cfg.write_text("scans:\n  verify_poles: false\n  merge_portals: false\n")
    assert run_cli(["segment-scans", trip, cfg_off, "--method", "net", "-c", cfg]) == 0
    got_on, got_off = _labels(on), _labels(off)
    n_scans = len(list((trip / "velodyne").glob("*.bin")))
    assert len(got_on) == len(got_off) == n_scans
    for a, b, c in zip(got_on, got_off, _labels(cfg_off), strict=True):
        assert (b == c).all()  # the config and the flags mean the same
        for lab in (a, b):
            mast = (lab & 0xFFFF) == 15
            assert ((lab >> 16) > 0).sum() == mast.sum()  # every mast point has an instance
    assert any((a != b).any() for a, b in zip(got_on, got_off, strict=True))
    assert "pole instance" in capsys.readouterr().err


def test_a_bad_verifier_in_the_config_is_one_line(trip, tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"scans:\n  verifier: {tmp_path / 'none.json'}\n")
    assert run_cli(["segment-scans", trip, tmp_path / "o", "--method", "net", "-c", cfg]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "pole verifier" in err[0]


def test_scans_without_intensities_get_one_warning(trip, tmp_path, capsys):
    import shutil

    dark = tmp_path / "dark"
    shutil.copytree(trip / "velodyne", dark / "velodyne")
    scans = sorted((dark / "velodyne").glob("*.bin"))
    pts = np.fromfile(scans[0], np.float32).reshape(-1, 4)
    pts[:, 3] = 0.0
    pts.tofile(scans[0])
    assert run_cli(["segment-scans", dark, tmp_path / "o", "--method", "net"]) == 0
    err = capsys.readouterr().err
    assert f"1 of {len(scans)} scan(s) have no intensities" in err
    assert len(list((tmp_path / "o").glob("*.label"))) == len(scans)
    assert run_cli(["segment-scans", trip, tmp_path / "o2", "--method", "net"]) == 0
    assert "no intensities" not in capsys.readouterr().err
