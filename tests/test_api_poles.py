"""``railseg.detect_poles``: the labels ``segment-scans`` writes, and each pole's foot."""

from __future__ import annotations

import numpy as np
import pytest
from cliruns import run_cli

import railseg
from railseg.errors import InputError


@pytest.fixture(scope="module")
def trip(tmp_path_factory):
    from synthetic.trip import generate_trip

    out = tmp_path_factory.mktemp("trip")
    return generate_trip(out, seed=31, duration=1.5, progress=False, columns=512)


@pytest.mark.parametrize("method", ["classical", "net"])
def test_labels_equal_the_commands(trip, tmp_path, method):
    assert run_cli(["segment-scans", trip, tmp_path / "lab", "--method", method]) == 0
    scans = sorted((trip / "velodyne").glob("*.bin"))[::4]
    found = 0
    for scan in scans:
        pts = np.fromfile(scan, np.float32).reshape(-1, 4)
        poles = railseg.detect_poles(pts, method=method)
        written = np.fromfile(tmp_path / "lab" / f"{scan.stem}.label", np.uint32)
        assert np.array_equal(poles.labels, written)
        assert np.array_equal(poles.instance, written >> 16)
        assert np.array_equal(poles.classes == 4, (written & 0xFFFF) == 15)
        # each landmark is an instance of the labels, its foot the mean xy of its points
        for i, foot in zip(poles.ids, poles.feet, strict=True):
            on = poles.instance == i
            assert on.sum() >= 8
            assert np.allclose(foot, pts[on, :2].astype(np.float64).mean(axis=0))
        assert np.all(poles.sigma > 0) and len(poles.sigma) == len(poles) == len(poles.height)
        found += len(poles)
    assert found > 0


def test_a_scan_of_three_columns_and_an_empty_scan():
    rng = np.random.default_rng(1)
    pole = np.column_stack([8 + rng.normal(0, 0.05, (300, 2)), rng.uniform(0, 7, 300)])
    ground = np.column_stack([rng.uniform(-30, 30, (3000, 2)), np.zeros(3000)])
    found = railseg.detect_poles(np.vstack([pole, ground]), method="classical")
    assert len(found) == 1 and np.allclose(found.feet, [[8.0, 8.0]], atol=0.05)
    empty = railseg.detect_poles(np.zeros((0, 4), np.float32), method="classical")
    assert len(empty) == 0 and empty.labels.shape == (0,)


@pytest.mark.parametrize(
    ("points", "kwargs", "says"),
    [
        (np.zeros((4, 5)), {}, "(N, 3) or (N, 4)"),
        (np.array([[0.0, np.nan, 0.0, 1.0]]), {}, "NaN or infinite"),
        (np.zeros((4, 4)), {"method": "radar"}, "unknown --method"),
        (np.zeros((4, 4)), {"model": "missing.onnx"}, "missing.onnx"),
    ],
)
def test_bad_scans_are_one_line(tmp_path, monkeypatch, points, kwargs, says):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError) as exc:
        railseg.detect_poles(points, **kwargs)
    assert says in str(exc.value) and "\n" not in str(exc.value)
