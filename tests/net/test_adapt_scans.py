"""railseg adapt-scans: a scan model, its card and its verifier from a trip's own scans and map;
the same seed and steps give the same weights; bad input is one line and exit 2 with no model
written; Ctrl-C exits 130 with no model. The teacher's rules on hand-made candidates."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import onnx
import pytest
from onnx import numpy_helper
from scipy.spatial import cKDTree

from railseg.cli import main
from railseg.scans.adapt_teacher import (
    NEGATIVE,
    POSITIVE,
    UNSURE,
    Candidate,
    ScanCandidates,
    TeacherConfig,
    candidates,
    scan_labels,
    verdicts,
)
from railseg.scans.pole_width import WidthBounds

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def trip(tmp_path_factory):
    from synthetic.trip import generate_trip

    out = tmp_path_factory.mktemp("adapt_scans") / "trip"
    return generate_trip(out, seed=7791, duration=0.3, progress=False, columns=512)


def _copy(trip: Path, dst: Path, drop: str | None = None) -> Path:
    """The trip without ``drop``; its scans linked, not copied."""
    dst.mkdir()
    for p in trip.iterdir():
        if p.name != drop:
            (dst / p.name).symlink_to(p.resolve()) if p.is_dir() else shutil.copy(p, dst / p.name)
    return dst


def _fails(argv: list[str], capsys, match: str) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    assert match in err and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1, err


def _weights(path: Path) -> list[np.ndarray]:
    return [numpy_helper.to_array(t) for t in onnx.load(str(path)).graph.initializer]


def test_adapt_scans_writes_model_card_and_verifier_and_repeats(trip, tmp_path, capsys):
    import railseg

    before = {p.name: p.read_bytes() for p in (trip / "velodyne").iterdir()}
    out = [tmp_path / "a.onnx", tmp_path / "b.onnx"]
    main(["adapt-scans", str(trip), str(out[0]), "--steps", "2", "--no-progress"])
    assert "map masts" in capsys.readouterr().err
    card = railseg.adapt_scans(trip, out[1], steps=2)
    assert all(np.array_equal(x, y) for x, y in zip(*map(_weights, out), strict=True))
    saved = json.loads(out[0].with_suffix(".json").read_text())
    meta = {p.key: p.value for p in onnx.load(str(out[0])).metadata_props}
    assert json.loads(meta["card"])["steps"] == saved["steps"] == card.steps == [2]
    assert saved["placement"] == ["gnss"] and saved["map_masts"] > 0
    assert saved["scans_used"] == saved["scans"] == len(before)
    assert {"positive", "negative", "unsure"} <= set(saved["candidates"][0])
    ver = json.loads(out[0].with_suffix(".verify.json").read_text())
    assert ver["features"] and 0 <= ver["threshold"] <= 1
    assert {p.name: p.read_bytes() for p in (trip / "velodyne").iterdir()} == before
    # the adapted model labels the trip, with the verifier beside it
    from railseg.scans.pole_verify import verifier_for

    assert verifier_for(out[0]) == out[0].with_suffix(".verify.json")
    labels = tmp_path / "labels"
    main(["segment-scans", str(trip), str(labels), "--method", "net", "--model", str(out[0])])
    assert len(list(labels.glob("*.label"))) == len(before)


def test_a_base_keeps_its_own_verifier_where_none_is_refitted(trip, tmp_path):
    import railseg
    from railseg.scans.pole_verify import MODEL, beside

    base = tmp_path / "base.onnx"
    shutil.copy(ROOT / "railseg" / "models" / "scan.onnx", base)
    own = json.loads(MODEL.read_text())
    own["threshold"] = 0.123  # not the shipped verifier
    beside(base).write_text(json.dumps(own))
    out = tmp_path / "out.onnx"
    card = railseg.adapt_scans(trip, out, steps=1, base=base)
    assert not card.verifier["refitted"]  # 3 scans: too few instances to refit on
    assert beside(out).read_bytes() == beside(base).read_bytes()


def test_adapt_scans_refuses_bad_input_with_one_line(trip, tmp_path, capsys):
    out = tmp_path / "m.onnx"
    args = ["--steps", "1", "--no-progress"]
    no_map = _copy(trip, tmp_path / "no_map", drop="map.osm")
    _fails(["adapt-scans", str(no_map), str(out), *args], capsys, "cannot build a teacher")
    bare = _copy(trip, tmp_path / "bare", drop="map.osm")
    text = (trip / "map.osm").read_text()
    (bare / "map.osm").write_text(text.replace("catenary_mast", "pole"))
    _fails(["adapt-scans", str(bare), str(out), *args], capsys, "cannot build a teacher")
    no_gnss = _copy(trip, tmp_path / "no_gnss", drop="gnss.csv")
    _fails(["adapt-scans", str(no_gnss), str(out), *args], capsys, "no GNSS")
    als = ROOT / "railseg" / "models" / "als.onnx"
    _fails(["adapt-scans", str(trip), str(out), "--base", str(als), *args], capsys, "not a scan")
    _fails(["adapt-scans", str(trip), str(tmp_path / "no" / "m.onnx"), *args], capsys, "not exist")
    _fails(["adapt-scans", str(trip), str(trip / "m.onnx"), *args], capsys, "refusing to write")
    assert not list(tmp_path.glob("m.*")) and not list(trip.glob("m.*"))


@pytest.mark.skipif(os.name != "posix", reason="signals")
def test_ctrl_c_leaves_no_model(trip, tmp_path):
    out = tmp_path / "m.onnx"
    cmd = [sys.executable, "-m", "railseg", "adapt-scans", str(trip), str(out),
           "--steps", "100000", "--no-progress"]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, text=True, preexec_fn=_dfl)
    time.sleep(10)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert not list(tmp_path.glob("m.*"))


def _dfl() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _scan(feet: list, agree: list, mast_p: list) -> tuple[np.ndarray, ScanCandidates]:
    """A scan of one 20-point pole per foot (sensor frame) over a flat ground."""
    rng = np.random.default_rng(0)
    parts, cands, start = [], [], 0
    for (x, y), a, p in zip(feet, agree, mast_p, strict=True):
        parts.append(np.column_stack([np.full((20, 2), (x, y)), np.linspace(0, 6, 20)]))
        cands.append(Candidate(np.arange(start, start + 20), np.array([x, y]), "net", a, p))
        start += 20
    ground = np.column_stack([rng.uniform(-40, 40, (500, 2)), np.zeros(500)])
    xyz = np.vstack([*parts, ground])
    context = np.zeros(len(xyz), np.uint8)
    return xyz, ScanCandidates(cands, context, np.zeros(len(xyz), np.uint8))


def test_teacher_rules_on_placed_candidates():
    cfg = TeacherConfig(radius_m=4.0)
    # sensor at (100, 0) heading +y: sensor x is map +y, sensor y (left) is map -x
    pose = np.array([100.0, 0.0, np.pi / 2])
    masts = cKDTree(np.array([[97.0, 10.0], [97.0, 60.0]]))
    feet = [(10, 3), (30, 3), (30, -3), (13, 3), (40, 3), (200, 3), (200, 5), (200, 8), (50, 3)]
    agree = [False, False, True, False, True, True, False, True, True]
    mast_p = [0.9, 0.9, 0.9, 0.1, 0.1, 0.9, 0.9, 0.1, 0.9]
    lateral = np.array([3, 3, 3, 3, 3, 3, 3, 3, 9.0])  # the last: farther out than masts stand
    xyz, sc = _scan(feet, agree, mast_p)
    v = verdicts(sc, pose, masts, cfg, lateral, lateral_max=5.0)
    expect = [
        POSITIVE,  # plausible, on a mapped mast
        UNSURE,  # plausible, 20 m from every mapped mast, one source only
        POSITIVE,  # plausible, as far, both sources: a mast the map misses
        UNSURE,  # implausible, 3 m from a mapped mast (a piece of cantilever, say)
        NEGATIVE,  # implausible, 20 m from every mapped mast
        POSITIVE,  # no mapped mast within 80 m: plausible and agreed
        UNSURE,  # ... plausible, one source
        NEGATIVE,  # ... implausible
        NEGATIVE,  # plausible but 9 m from the rails, 10 m from a mapped mast: a lamp post
    ]
    assert v.tolist() == expect
    labels, weights, counts = scan_labels(xyz, sc, v, cfg)
    assert (labels[:20] == 4).all() and (labels[20:40] == 255).all()
    assert (labels[80:100] == 0).all() and (weights[80:100] == 1).all()
    assert (weights[20:40] == 0).all() and (weights[:20] == 1).all()
    assert (counts.positive, counts.negative, counts.unsure) == (3, 3, 3)
    assert verdicts(sc, pose, None, cfg).tolist()[:3] == [UNSURE, UNSURE, POSITIVE]


def _seen_post(x: float, y: float, radius: float, step: float = np.radians(0.18)) -> np.ndarray:
    """The near side of an upright round post (axis x, y; 0 to 7 m up), ray by ray."""
    d, centre = np.hypot(x, y), np.arctan2(y, x)
    half = np.arcsin(radius / d)
    az = np.arange(np.ceil((centre - half) / step), np.floor((centre + half) / step) + 1) * step
    b = np.cos(az) * x + np.sin(az) * y
    t = b - np.sqrt(np.maximum(b**2 - (d**2 - radius**2), 0.0))
    z = np.arange(0.0, 7.0, 0.2)
    xy = np.repeat(np.column_stack([np.cos(az) * t, np.sin(az) * t]), len(z), axis=0)
    return np.column_stack([xy, np.tile(z, len(az))])


def test_a_thin_candidate_is_not_plausible():
    """A thin post (0.1 m) that both sources call a pole is no plausible mast; a 0.4 m mast is."""
    mast, post = _seen_post(12.0, 3.2, 0.2), _seen_post(14.0, -3.2, 0.05)
    xyz = np.vstack([mast, post])
    idx = np.full(len(xyz), 4, np.uint8)
    probs = np.full((len(xyz), 5), 0.01, np.float32)
    probs[:, 4] = 0.96
    cls = np.concatenate([np.full(len(mast), 1), np.full(len(post), 2)]).astype(np.uint32)
    sc = candidates(xyz, idx, probs, cls, TeacherConfig())
    by_source = {(c.source, round(float(c.foot[1]))): c.mast_p for c in sc.candidates}
    assert by_source == {("classical", 3): 1.0, ("classical", -3): 0.0,
                         ("net", 3): 1.0, ("net", -3): 0.0}  # fmt: skip
    off = candidates(xyz, idx, probs, cls, TeacherConfig(widths=WidthBounds(least_m=0.0)))
    assert [c.mast_p for c in off.candidates] == [1.0] * 4
