"""The shipped scan model reads the scale-free intensity: a scan gets the same labels whatever
the sensor's intensity scale (bench/results/scan_poles_dev_gain*.md measures it on 300 scans)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest

from railseg.net.runtime import OnnxSegmenter
from railseg.scans.labels import label_scan, read_bin
from railseg.segment_tile import MODELS


@pytest.fixture(scope="module")
def scan() -> np.ndarray:
    from synthetic.trip import generate_trip

    with tempfile.TemporaryDirectory() as d:
        trip = generate_trip(Path(d), seed=7792, duration=0.1, progress=False, columns=512)
        return read_bin(sorted((trip / "velodyne").glob("*.bin"))[0])


def test_shipped_scan_model_labels_do_not_depend_on_the_intensity_scale(scan) -> None:
    seg = OnnxSegmenter(MODELS / "scan.onnx", threads=1, preset="scan")
    assert seg.cfg.intensity == "median"
    base = label_scan(scan, "net", seg)
    assert (base & 0xFFFF).max() > 0 and len(base) == len(scan)  # something beyond "other"
    for gain in (0.5, 2.0):
        scaled = scan.copy()
        scaled[:, 3] = np.clip(scaled[:, 3] * gain, 0.0, None)
        same = np.mean(label_scan(scaled, "net", seg) == base)
        assert same > 0.999, (gain, same)
