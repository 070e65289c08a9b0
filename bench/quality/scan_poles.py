"""Scan quality of the pole landmark sources: the network beside the classical detector.

On held-out synthetic trips (seeds never used for training or selection), every scan is
labelled by ``railseg.scans.labels.label_scan`` with ``--method classical`` and with the network
(``--model``, the shipped ``railseg/models/scan.onnx`` by default), and scored against the
trip's ``labels/``:

- mast/pole point IoU, pooled over all scans (lamp and signal posts are not masts);
- per pole (``railseg.scans.pole_scores``: an instance with >= 10 points within 60 m): precision and
  recall, with the counts;
- median milliseconds per scan of each method (one process, side by side);
- the network again with ``--min-pole-confidence`` (``MIN_POLE_CONFIDENCE`` here):
  pole instances of a lower mean mast probability dropped;
- the network with the pole verifier and the portal merge (``railseg.scans.pole_verify``,
  ``railseg.scans.pole_portals``: the ``segment-scans`` default), and with the verifier alone.

The network runs once per scan; each network row's time is the network's plus its own steps.
The mast IoU is given twice: with every truth point, and with the points of truth code 0
(*ignore*: cantilevers, registration arms) left out, as the class map says.

    python -m bench.quality.scan_poles --seeds 7600 7601 --duration 3

``--trip DIR`` (repeatable) scores existing trip folders instead of generated seeds (e.g. a
trip that ``railseg adapt-scans`` adapted ``--model M.onnx`` on; its ``M.verify.json`` is
read as ``segment-scans`` reads it).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from bench.paths import DATA, RESULTS, ROOT
from railseg.net.runtime import OnnxSegmenter
from railseg.scans.labels import (
    encode,
    label_scan,
    net_instances,
    read_bin,
)
from railseg.scans.pole_scores import MAST_CODE, PoleCounts, score_poles
from railseg.scans.pole_verify import load_verifier, verifier_for

#: a least mean mast probability of network pole instances (``--min-pole-confidence``),
#: chosen on development trips (seeds 7700/7701: median 0.96 for real masts against 0.76 for
#: other poles; pole precision 0.74 -> 0.89, recall 0.83 -> 0.74). On the held-out trips of
#: this bench it gave
#: precision 0.74 -> 0.80 and recall 0.87 -> 0.70, so it is an option, not the default.
MIN_POLE_CONFIDENCE = 0.8

SHIPPED = ROOT / "railseg" / "models" / "scan.onnx"


def trip_dir(root: Path, seed: int, duration: float, poles: str) -> Path:
    """A held-out trip folder, generated once (``python -m synthetic trip``)."""
    out = root / f"trip_{seed}_{poles}_{duration:g}s"
    if not (out / "velodyne").is_dir():
        cmd = [sys.executable, "-m", "synthetic", "trip", str(out), "--seed", str(seed)]
        cmd += ["--duration", str(duration), "--poles", poles, "--no-progress"]
        subprocess.run(cmd, check=True)
    return out


class Score:
    """Pooled mast point IoU, per-pole counts and per-scan times of one method."""

    def __init__(self) -> None:
        self.inter = self.union = self.union_kept = 0
        self.poles = PoleCounts()
        self.ms: list[float] = []

    def add(self, xyz: np.ndarray, truth: np.ndarray, pred: np.ndarray, ms: float) -> None:
        t, p = (truth & 0xFFFF) == MAST_CODE, (pred & 0xFFFF) == MAST_CODE
        self.inter += int((t & p).sum())
        self.union += int((t | p).sum())
        self.union_kept += int(((t | p) & ((truth & 0xFFFF) != 0)).sum())
        self.poles += score_poles(xyz, truth, pred)
        self.ms.append(ms)

    def row(self, name: str) -> str:
        c = self.poles
        iou = self.inter / self.union if self.union else float("nan")
        kept = self.inter / self.union_kept if self.union_kept else float("nan")
        counts = f"{c.true_pos} / {c.predicted} / {c.truth}"
        head = f"| {name} | {iou:.3f} | {kept:.3f} | {c.precision:.3f} | {c.recall:.3f} |"
        return f"{head} {counts} | {np.median(self.ms):.1f} |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, default=SHIPPED)
    ap.add_argument("--seeds", type=int, nargs="+", default=[7600, 7601])
    ap.add_argument("--duration", type=float, default=4.0, help="seconds of each trip")
    ap.add_argument("--poles", choices=["many", "few"], default="many")
    ap.add_argument("--data", type=Path, default=DATA / "scan_poles")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--name", default="scan_poles")
    ap.add_argument(
        "--verifier",
        type=Path,
        default=None,
        help="pole verifier JSON (default: MODEL.verify.json beside --model, else the shipped)",
    )
    ap.add_argument(
        "--trip", type=Path, action="append", default=None, help="score this trip folder instead"
    )
    ap.add_argument(
        "--intensity-gain",
        type=float,
        default=1.0,
        help="multiply every scan's intensities (another sensor's scale)",
    )
    a = ap.parse_args()
    net = OnnxSegmenter(a.model, threads=a.threads, preset="scan")
    ver_path = verifier_for(a.model, a.verifier)
    ver = load_verifier(ver_path)
    rows = {
        "classical": "classical detector",
        "net": "network",
        "net_sure": f"network, `--min-pole-confidence {MIN_POLE_CONFIDENCE}`",
        "verified": "network + pole verifier + portal merge (`segment-scans` default)",
        "verify_only": "network + pole verifier, `--no-merge-portals`",
    }
    sure = MIN_POLE_CONFIDENCE
    steps = {
        "net": (0.0, None, False),
        "net_sure": (sure, None, False),
        "verified": (0.0, ver, True),
        "verify_only": (0.0, ver, False),
    }
    scores = {k: Score() for k in rows}
    trips = a.trip or [trip_dir(a.data, s, a.duration, a.poles) for s in a.seeds]
    for trip in trips:
        for scan in sorted((trip / "velodyne").glob("*.bin")):
            pts = read_bin(scan)
            pts[:, 3] *= np.float32(a.intensity_gain)
            truth = np.fromfile(trip / "labels" / f"{scan.stem}.label", dtype=np.uint32)
            t0 = time.perf_counter()
            pred = label_scan(pts, "classical")
            scores["classical"].add(pts[:, :3], truth, pred, 1e3 * (time.perf_counter() - t0))
            t0 = time.perf_counter()
            idx, probs = net.predict(pts[:, :3], pts[:, 3])
            t_net = time.perf_counter() - t0
            for key, (least, v, portals) in steps.items():
                t0 = time.perf_counter()
                out = net_instances(pts[:, :3], idx, probs, least, v, portals)
                ms = 1e3 * (t_net + time.perf_counter() - t0)
                scores[key].add(pts[:, :3], truth, encode(*out), ms)
    n = len(scores["net"].ms)
    load = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    lines = [
        f"# {a.name}",
        "",
        f"`python -m bench.quality.scan_poles {' '.join(sys.argv[1:])}`",
        "",
        f"- model `{a.model.name}`; {n} scans from trips {', '.join(p.name for p in trips)} "
        f"(--poles {a.poles}); {a.threads} onnxruntime threads; load {load} at the end; "
        f"verifier `{ver_path or 'shipped'}`; intensities x {a.intensity_gain:g}",
        "- a pole: a mast instance with >= 10 points within 60 m (`railseg/scans/pole_scores.py`); "
        f"mast = LAS code {MAST_CODE}, lamp and signal posts are not masts",
        "",
        "| method | mast point IoU | mast IoU, code 0 ignored | pole precision | pole recall "
        "| TP / predicted / truth | ms per scan (median) |",
        "|---|---|---|---|---|---|---|",
        *(scores[k].row(name) for k, name in rows.items()),
        "",
    ]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{a.name}.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
