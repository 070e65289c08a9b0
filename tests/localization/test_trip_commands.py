"""segment-scans and replay as an unlucky user meets them: outputs never inside inputs,
bad scans and frames refused in one line, outputs all or nothing, interrupts that say what was
written, and a property over random broken trips."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from cliruns import run_cli
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from loc_trips import make_trip

CONFIG = "localization:\n  odometry:\n    deskew: false\n  filter:\n    particles: 100\n"


@pytest.fixture(scope="module")
def trip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = make_trip(tmp_path_factory.mktemp("tc") / "trip", scans=8)
    (root / "labels").mkdir()
    for k in range(8):
        np.full(5, 7, np.uint32).tofile(root / "labels" / f"{k:06d}.label")  # "truth"
    return root


@pytest.fixture(scope="module")
def cfg(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cfg") / "loc.yaml"
    path.write_text(CONFIG)
    return path


def _tree(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
    }


def _copy(trip: Path, dst: Path) -> Path:
    shutil.copytree(trip, dst)
    return dst


def _replay(trip: Path, out: Path, cfg: Path) -> list:
    return ["replay", trip, "--out", out, "--landmarks", "classical", "--config", cfg,
            "--no-progress"]  # fmt: skip


@pytest.mark.parametrize("where", ["labels", "labels/x", "velodyne", "times.txt", "."])
def test_segment_scans_never_writes_into_the_trip_inputs(trip, tmp_path, capsys, where):
    before = _tree(trip)
    assert run_cli(["segment-scans", trip, trip / where, "--method", "classical"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert _tree(trip) == before


@pytest.mark.parametrize("where", ["labels", "velodyne/out", "gnss.csv", "."])
def test_replay_never_writes_into_the_trip_inputs(trip, cfg, tmp_path, capsys, where):
    before = _tree(trip)
    assert run_cli(_replay(trip, trip / where, cfg)) == 2
    assert "Traceback" not in capsys.readouterr().err
    assert _tree(trip) == before


def test_a_bad_scan_leaves_the_label_folder_as_it_was(trip, tmp_path, capsys):
    t2 = _copy(trip, tmp_path / "t")
    pts = np.fromfile(t2 / "velodyne" / "000006.bin", np.float32).reshape(-1, 4)
    pts[3, 0] = np.nan
    pts.tofile(t2 / "velodyne" / "000006.bin")
    out = tmp_path / "pred"
    out.mkdir()
    (out / "000000.label").write_bytes(b"old")
    assert run_cli(["segment-scans", t2, out, "--method", "classical"]) == 2
    err = capsys.readouterr().err
    assert "000006.bin" in err and "NaN" in err and f"no label file written to {out}" in err
    assert _tree(out) == {"000000.label": b"old"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pred", "t"]  # no temporary folder


@pytest.mark.parametrize("how", ["noorigin", "nanscan", "infscan"])
def test_replay_refuses_a_frame_without_origin_and_scans_of_nan(trip, cfg, tmp_path, capsys, how):
    t2 = _copy(trip, tmp_path / "t")
    if how == "noorigin":
        (t2 / "frame.json").write_text('{"crs": "EPSG:25832"}')
    else:
        pts = np.fromfile(t2 / "velodyne" / "000002.bin", np.float32).reshape(-1, 4)
        pts[:, 1] = np.nan if how == "nanscan" else np.inf
        pts.tofile(t2 / "velodyne" / "000002.bin")
    out = tmp_path / "result"
    assert run_cli(_replay(t2, out, cfg)) == 2
    err = capsys.readouterr().err
    assert ("origin" in err) if how == "noorigin" else ("000002.bin" in err)
    assert not out.exists() and len(err.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def long_trip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_trip(tmp_path_factory.mktemp("tl") / "trip", scans=240)


def _interrupted(args: list, sig: int, after: float, marker: Path | None = None) -> tuple[int, str]:
    """Run ``railseg ARGS`` and send ``sig`` ``after`` s after ``marker`` (a glob) appears, or
    after the start."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "railseg", *map(str, args)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    t0 = time.monotonic()
    while marker is not None and not list(marker.parent.glob(marker.name)):
        assert proc.poll() is None and time.monotonic() - t0 < 60, "never began writing"
        time.sleep(0.02)
    time.sleep(after)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, out + err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_segment_scans_writes_no_label_and_says_so(long_trip, tmp_path, sig):
    out = tmp_path / "pred"
    args = ["segment-scans", long_trip, out, "--method", "net", "--threads", "1"]
    rc, text = _interrupted(args, sig, 0.05, tmp_path / ".pred.railseg-*")
    assert rc == 128 + sig and "Traceback" not in text, text
    assert "of 240 scans; no label file written" in text and not out.exists()
    assert list(tmp_path.iterdir()) == []  # the temporary folder is gone too


@pytest.fixture(scope="module")
def longer_trip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_trip(tmp_path_factory.mktemp("tr") / "trip", scans=200)


@pytest.mark.parametrize(("sig", "after"), [(signal.SIGINT, 1.5), (signal.SIGTERM, 2.5)])
def test_an_interrupted_replay_writes_every_output_or_none(longer_trip, cfg, tmp_path, sig, after):
    out = tmp_path / "result"
    rc, text = _interrupted(_replay(longer_trip, out, cfg), sig, after)
    names = sorted(p.name for p in out.iterdir()) if out.exists() else []
    full = ["confidence.csv", "estimate.tum", "groundtruth.tum", "metrics.json", "replay.png"]
    assert "Traceback" not in text
    if rc == 0 or "outputs were written" in text or "outputs were all written" in text:
        assert names == full
    else:
        assert rc == 128 + sig and names == [], text
        # the replay's own account, or (a signal before the replay set up its own, as on a
        # loaded machine) the command line's: every output renamed into place whole or absent
        said = ("nothing was written", "nothing was read or written", "complete or absent")
        assert any(s in text for s in said), text
        assert list(tmp_path.iterdir()) == []


BREAKS = st.sampled_from(
    ["none", "drop_times", "drop_gnss", "drop_frame", "drop_map", "garbage_times", "garbage_gnss",
     "garbage_frame", "garbage_map", "nan_scan", "short_scan", "shuffle_gnss", "empty_scan",
     "drop_scans"]
)  # fmt: skip


def _break(root: Path, how: str, rng: np.random.Generator) -> None:
    scan = root / "velodyne" / f"{int(rng.integers(8)):06d}.bin"
    names = {"times": "times.txt", "gnss": "gnss.csv", "frame": "frame.json", "map": "map.osm"}
    kind, _, part = how.partition("_")
    if kind == "drop" and part in names:
        (root / names[part]).unlink(missing_ok=True)
    elif kind == "garbage" and (root / names[part]).exists():
        (root / names[part]).write_bytes(rng.integers(0, 256, 64, dtype=np.uint8).tobytes())
    elif not scan.exists():
        return
    elif how == "nan_scan":
        pts = np.fromfile(scan, np.float32).reshape(-1, 4)
        pts[rng.integers(len(pts)), int(rng.integers(3))] = np.nan
        pts.tofile(scan)
    elif how == "short_scan":
        scan.write_bytes(scan.read_bytes()[:-6])
    elif how == "empty_scan":
        scan.write_bytes(b"")
    elif how == "drop_scans":
        shutil.rmtree(root / "velodyne")
        (root / "velodyne").mkdir()
    elif how == "shuffle_gnss":
        try:
            lines = (root / "gnss.csv").read_text().splitlines()
        except (OSError, UnicodeDecodeError):
            return  # an earlier break dropped or garbled it
        if not lines or any(len(ln.split(",")) != 5 for ln in lines[1:]):
            return
        cols = list(rng.permutation(5))
        rows = [",".join(np.array(ln.split(","))[cols]) for ln in lines[1:]]
        (root / "gnss.csv").write_text("\n".join([lines[0], *rows]) + "\n")


@settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(breaks=st.lists(BREAKS, min_size=1, max_size=2), seed=st.integers(0, 2**16))
@example(breaks=["garbage_gnss", "shuffle_gnss"], seed=0)  # a shuffle after the file is gone
@example(breaks=["drop_gnss", "shuffle_gnss"], seed=0)
def test_random_broken_trips_exit_0_or_2_and_leave_all_or_nothing(trip, cfg, tmp_path_factory,
                                                                  breaks, seed):  # fmt: skip
    base = tmp_path_factory.mktemp("prop")
    t2 = _copy(trip, base / "t")
    rng = np.random.default_rng(seed)
    for how in breaks:
        _break(t2, how, rng)
    before = _tree(t2)
    for args, out, n in (
        (["segment-scans", t2, base / "lab", "--method", "classical"], base / "lab", 8),
        (_replay(t2, base / "rep", cfg), base / "rep", 5),
    ):
        code = run_cli(args)
        assert code in (0, 2), (breaks, args[0], code)
        files = list(out.iterdir()) if out.exists() else []
        assert len(files) == (n if code == 0 else 0), (breaks, args[0], code)
    assert _tree(t2) == before  # inputs are never modified
