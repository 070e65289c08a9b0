"""The end-to-end demo on its smallest setting: every stage runs and the summary holds figures."""

import json

from railseg.demo import run


def test_demo_end_to_end(tmp_path):
    summary = run(tmp_path / "demo", seed=3, tiles=1, trip_s=1.0)
    text = summary.read_text()
    assert "IoU, classical robust" in text and "IoU, classical seed" in text
    data = json.loads((tmp_path / "demo" / "summary.json").read_text())
    assert set(data["iou"]) == {"robust", "seed"}
    assert data["throughput_pts_s"]["robust"] > 0
    for png in ("iou.png", "truth_tile_000.png", "robust_tile_000.png"):
        assert (tmp_path / "demo" / png).stat().st_size > 10_000
    assert data["poles"]["scans"] == 10
