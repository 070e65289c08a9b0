"""railseg.io.las against raw laspy, and against another railseg checkout, side by side.

For a 5M-point LAS and LAZ file: read (railseg ``read_tile`` vs ``laspy.read``) and the
prediction pass (``read_tile`` then ``write_prediction`` of that Tile vs laspy read + write),
alternated so machine noise hits both alike, with the pass's peak RSS in a fresh process.
``--against DIR`` also times the same pass with the railseg checkout at DIR (e.g. a worktree
of an older commit: ``git worktree add /tmp/io_base <commit>``), each in its own process, in
alternating rounds; its older API is called the way its ``segment_file`` called it.
Writes the table to bench/results/io.md.

    python -m bench.speed.las_io [--points 5000000] [--repeat 3] [--against /tmp/io_base]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import laspy
import numpy as np

from bench.paths import RESULTS, ROOT
from railseg.io import las as L


def make_file(path: Path, n: int, seed: int = 0) -> None:
    """A random LAS 1.4 point format 6 file of ``n`` points (a 200 m square)."""
    rng = np.random.default_rng(seed)
    header = laspy.LasHeader(point_format=6, version="1.4")
    header.scales = [0.001] * 3
    header.offsets = [85000.0, 446000.0, 0.0]
    las = laspy.LasData(header)
    las.x = 85000 + rng.uniform(0, 200, n)
    las.y = 446000 + rng.uniform(0, 200, n)
    las.z = rng.uniform(0, 20, n)
    las.intensity = rng.integers(0, 4000, n, dtype=np.uint16)
    las.classification = rng.choice([1, 2], n).astype(np.uint8)
    las.gps_time = np.sort(rng.uniform(0, 100, n))
    las.write(path)


def raw_tile(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The same arrays as railseg's read_tile, with plain laspy: float64 xyz and classification."""
    las = laspy.read(path)
    xyz = np.stack([np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)], axis=1)
    return xyz, np.asarray(las.classification)


def side_by_side(
    raw: Callable[[], object], ours: Callable[[], object], repeat: int
) -> tuple[float, float]:
    """Best time of each, run alternately so that machine noise hits both alike."""
    t_raw, t_ours = [], []
    for _ in range(repeat):
        for fn, acc in ((raw, t_raw), (ours, t_ours)):
            t = time.perf_counter()
            fn()
            acc.append(time.perf_counter() - t)
    return min(t_raw), min(t_ours)


#: One prediction pass (read_tile, then write_prediction) with the railseg of the current
#: directory (``python -c`` puts it first on the path), timed ``repeat`` times in this process;
#: prints the times and the peak RSS (VmHWM, MB) as JSON.
PASS = """
import inspect, json, sys, time
import numpy as np
from railseg.io import las as L
src, dst, repeat = sys.argv[1], sys.argv[2], int(sys.argv[3])
tile_api = "tile" in inspect.signature(L.write_prediction).parameters
def hwm():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM"):
            return int(line.split()[1]) / 1024
def one_pass():
    if tile_api:
        t = L.read_tile(src)
        L.write_prediction(t, dst, np.zeros(len(t), np.uint8))
    else:  # as the older segment_file: LAZ records kept, LAS read again by the writer
        t = L.read_tile(src, keep_records=src.endswith(".laz"))
        L.write_prediction(src, dst, np.zeros(len(t), np.uint8), records=t.records)
base, times = hwm(), []
for _ in range(repeat):
    t0 = time.perf_counter()
    one_pass()
    times.append(time.perf_counter() - t0)
print(json.dumps({"times": times, "base": base, "peak": hwm()}))
"""


def run_pass(root: Path, src: Path, dst: Path, repeat: int) -> dict:
    """Run :data:`PASS` with the railseg at ``root`` in a fresh process (run in ``root``)."""
    out = subprocess.run(
        [sys.executable, "-c", PASS, str(src), str(dst), str(repeat)],
        capture_output=True,
        text=True,
        check=True,
        cwd=root,
    )
    return json.loads(out.stdout.splitlines()[-1])


def against(other: Path, src: Path, tmp: Path, rounds: int) -> tuple[float, float, float, float]:
    """(best s here, best s there, peak MB here, peak MB there), in alternating rounds."""
    best = {ROOT: [], other: []}
    peak = {ROOT: 0.0, other: 0.0}
    for _ in range(rounds):
        for root in (other, ROOT):
            r = run_pass(root, src, tmp / f"cmp{src.suffix}", 1)
            best[root] += r["times"]
            peak[root] = max(peak[root], r["peak"])
    return min(best[ROOT]), min(best[other]), peak[ROOT], peak[other]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=5_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--against", type=Path, help="another railseg checkout to time beside")
    args = ap.parse_args()
    n = args.points
    rows, cmp_rows = [], []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for suffix in (".las", ".laz"):
            src = tmp / f"bench{suffix}"
            make_file(src, n) if suffix == ".las" else laspy.read(tmp / "bench.las").write(src)
            raw_dst, our_dst = tmp / f"raw{suffix}", tmp / f"ours{suffix}"
            idx = np.zeros(n, np.uint8)
            t_raw_r, t_our_r = side_by_side(
                lambda s=src: raw_tile(s), lambda s=src: L.read_tile(s), args.repeat
            )
            t_raw_rw, t_our_rw = side_by_side(
                lambda s=src, d=raw_dst: laspy.read(s).write(d),
                lambda s=src, d=our_dst, i=idx: L.write_prediction(L.read_tile(s), d, i),
                args.repeat,
            )
            mem = run_pass(ROOT, src, our_dst, 1)
            rows.append((suffix, t_raw_r, t_our_r, t_raw_rw, t_our_rw, mem["base"], mem["peak"]))
            if args.against:
                cmp_rows.append((suffix, *against(args.against, src, tmp, args.repeat)))
    mpts = n / 1e6
    lines = [
        f"# railseg.io.las vs laspy ({n:,} points, best of {args.repeat})",
        "",
        "| file | laspy read (xyz f64 + class) | railseg read_tile | ratio "
        "| laspy read+write | railseg read_tile + write_prediction | ratio | pass peak RSS (MB) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for sfx, rr, orr, rrw, orw, base, peak in rows:
        lines.append(
            f"| {sfx} | {rr:.2f} s ({mpts / rr:.1f} Mpt/s) | {orr:.2f} s | {orr / rr:.2f}x "
            f"| {rrw:.2f} s ({mpts / rrw:.1f} Mpt/s) | {orw:.2f} s | {orw / rrw:.2f}x "
            f"| {peak:.0f} (interpreter+imports {base:.0f}) |"
        )
    if cmp_rows:
        lines += [
            "",
            f"Prediction pass beside {args.against} (one process per pass, alternating, "
            f"best of {args.repeat}):",
            "",
            "| file | that checkout | this checkout | speed-up | peak RSS there → here (MB) |",
            "|---|---|---|---|---|",
        ]
        for sfx, here, there, p_here, p_there in cmp_rows:
            lines.append(
                f"| {sfx} | {there:.2f} s | {here:.2f} s | {there / here:.2f}x "
                f"| {p_there:.0f} → {p_here:.0f} |"
            )
    text = "\n".join(lines) + "\n"
    print(text)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "io.md").write_text(text)


if __name__ == "__main__":
    main()
