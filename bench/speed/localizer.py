"""The Localizer's cost per scan: a replay's loop through ``Localizer.step`` beside the same
sensing and filter run directly.

    python -m bench.speed.localizer [--trip DIR] [--landmarks net] [--repeats 3]

On one trip (default: a synthetic one cached under ``bench/data/``, ``python -m synthetic trip
--seed 11 --duration 6``), with its scans read into memory first, two pipelines run scan by scan
side by side in this process: (a) ``Localizer.step`` as ``railseg replay`` calls it (the scan's
checks, the fixes due passed in, the estimate with its along-track position) and (b) the same
internals without the wrapper: :class:`~railseg.localization.replay_scans.Sensing` and
:class:`~railseg.localization.filterloop.FilterLoop` (``trip_loop``) as the replay ran them
before the Localizer. Each has its own detector, odometry and filter of the same seed; per scan
the two run one after the other, in an order alternating by scan and repeat, and each scan's
wall time is taken on its own. Checks that both give the same estimates bit for bit, and prints
per-scan times and the ratio (a) / (b) over every repeat (target at most 1.05).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench import paths
from railseg.localization.config import LocalizationConfig
from railseg.localization.filterloop import due_fixes, trip_loop, trip_priors
from railseg.localization.landmarks import make_detector
from railseg.localization.localizer import Localizer, detection_threads
from railseg.localization.mcl import RailMcl
from railseg.localization.replay import prepare
from railseg.localization.replay_scans import Sensing

TRIP = paths.DATA / "localizer_trip_s11"


def bench_trip() -> Path:
    """The synthetic trip of the bench (60 scans), generated once."""
    if not (TRIP / "times.txt").exists():
        cmd = [sys.executable, "-m", "synthetic", "trip", str(TRIP), "--seed", "11"]
        subprocess.run([*cmd, "--duration", "6"], check=True, cwd=paths.ROOT)
    return TRIP


def run_once(
    trip: Path, landmarks: str, seed: int, rep: int
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Per-scan wall seconds of (a) and (b) on every scan, and whether they agree; the order
    of the two alternates by scan and by ``rep``."""
    cfg = LocalizationConfig()
    with tempfile.TemporaryDirectory() as tmp:  # prepare checks an output folder; none written
        p = prepare(trip, Path(tmp) / "out", None, landmarks, None, cfg, None)
    tr, g = p.trip, p.trip.gnss
    scans = [tr.scan(k) for k in range(len(tr))]
    rows = np.column_stack([g.t, g.xy, g.std, g.z])
    due = due_fixes(tr.times, g.t, g.std <= cfg.measure.gnss_max_std_m)
    c = cfg.model_copy(update={"odometry": p.odometry})
    threads = detection_threads(cfg, None)
    period, speed = trip_priors(tr.times, p.fixes[0], p.fixes[1])
    loc = Localizer(p.rmap, c, seed=seed, landmarks=p.detector, period=period, start_speed=speed)
    loop = trip_loop(
        RailMcl(p.rmap, cfg.filter, cfg.measure, seed, cfg.tracks_seen, cfg.bend),
        cfg,
        tr.times,
        p.fixes,
    )
    sensing = Sensing(
        cfg, p.odometry, make_detector(landmarks, None, cfg.landmarks, threads), loc.rails
    )
    edge = int(p.rmap.nearest(p.fixes[1][0])[0][0])
    ta, tb = np.zeros(len(tr)), np.zeros(len(tr))
    same, done = True, 0

    def a(k: int) -> np.ndarray:
        nonlocal done
        fixes, done = (rows[done : due[k]] if due[k] > done else None), due[k]
        return loc.step(scans[k], tr.times[k], fixes).xy

    def b(k: int) -> np.ndarray:
        nonlocal edge
        sensed = sensing.sense(scans[k], loop.motion, p.rmap.gauge_of(edge, loc.rails.gauge))
        est = loop.step(tr.times[k], sensed)
        edge = int(est.edge)
        return est.xy

    try:
        for k in range(len(tr)):
            first_a = (k // 2 + k + rep) % 2 == 0  # each order on scans with and without the net
            order = ((a, ta), (b, tb)) if first_a else ((b, tb), (a, ta))
            out = []
            for fn, times in order:
                t0 = time.perf_counter()
                out.append(fn(k))
                times[k] = time.perf_counter() - t0
            same &= bool(np.array_equal(out[0], out[1]))
    finally:
        loc.close()
        sensing.close()
    return ta, tb, same


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trip", type=Path, default=None, help="a trip folder (default: generated)")
    ap.add_argument("--landmarks", default="net", choices=["net", "classical"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    trip = args.trip or bench_trip()
    ta, tb, same = [], [], True
    for rep in range(args.repeats):
        a, b, ok = run_once(trip, args.landmarks, args.seed, rep)
        ta.append(a)
        tb.append(b)
        same &= ok
    a, b = np.concatenate(ta), np.concatenate(tb)
    n = len(ta[0])
    print(f"trip {trip} ({n} scans), --landmarks {args.landmarks}, {args.repeats} repeats")
    print("| pipeline | mean ms/scan | median ms/scan |")
    print("|---|---|---|")
    print(f"| (a) Localizer.step | {1e3 * a.mean():.2f} | {1e3 * np.median(a):.2f} |")
    print(f"| (b) Sensing + FilterLoop | {1e3 * b.mean():.2f} | {1e3 * np.median(b):.2f} |")
    print(f"\n(a) / (b), total time: {a.sum() / b.sum():.4f} (target at most 1.05)")
    print(f"(a) / (b), median of the per-scan ratios: {np.median(a / b):.4f}")
    print(f"(a) - (b), mean per scan: {1e3 * (a - b).mean():+.3f} ms")
    print(f"the same estimates bit for bit: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
