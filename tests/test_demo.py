"""The end-to-end demo on its smallest setting: every stage runs and the summary holds figures."""

import json

import demo


def test_demo_end_to_end(tmp_path, capsys):
    out = tmp_path / "demo"
    argv = [
        "--out",
        str(out),
        "--seed",
        "3",
        "--tiles",
        "1",
        "--trip-seconds",
        "1",
        "--train-minutes",
        "0",
    ]  # fmt: skip  (the tiny training is tested in tests/net)
    assert demo.main(argv) == 0
    text = (out / "summary.md").read_text()
    assert "IoU, classical robust" in text and "IoU, classical seed" in text
    data = json.loads((out / "summary.json").read_text())
    assert {"robust", "seed"} <= set(data["iou"])
    assert "net, shipped model" in data["iou"] and "Network" in text  # the model ships
    assert data["throughput_pts_s"]["robust"] > 0
    for png in ("iou.png", "truth_tile_000.png", "robust_tile_000.png"):
        assert (out / png).stat().st_size > 10_000
    assert data["poles"]["scans"] == 10
    assert "Localization replay" in text and (out / "replay" / "estimate.tum").is_file()


def test_demo_bad_arguments(tmp_path, capsys):
    for argv, name in ((["--tiles", "0"], "--tiles"), (["--seed", "-1"], "--seed"),
                       (["--trip-seconds", "nan"], "--trip-seconds")):  # fmt: skip
        assert demo.main(["--out", str(tmp_path / "d"), *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("error: ") and name in err and "\n" not in err
    f = tmp_path / "file"
    f.write_text("x")
    assert demo.main(["--out", str(f)]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert not (tmp_path / "d").exists()
