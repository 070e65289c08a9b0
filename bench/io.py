"""railseg.io.las against raw laspy, side by side in one run.

Prints read, read+write (prediction pass) throughput for a 5M-point LAS and LAZ file, the
ratio railseg/laspy, and the peak memory of a chunked pass (in a fresh subprocess).
Writes the table to bench/results/io.md. Usage: python bench/io.py [--points 5000000]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import laspy
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from railseg.io import las as L  # noqa: E402


def make_file(path: Path, n: int, seed: int = 0) -> None:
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


def side_by_side(raw, ours, repeat: int) -> tuple[float, float]:
    """Best time of each, run alternately so that machine noise hits both alike."""
    t_raw, t_ours = [], []
    for _ in range(repeat):
        for fn, acc in ((raw, t_raw), (ours, t_ours)):
            t = time.perf_counter()
            fn()
            acc.append(time.perf_counter() - t)
    return min(t_raw), min(t_ours)


PEAK = """
import sys, numpy as np
from railseg.io import las as L
def hwm():  # peak resident set of this process (VmHWM), MB
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM"):
            return int(line.split()[1]) / 1024
src, dst, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
base = hwm()
for _ in L.iter_chunks(src):
    pass
L.write_prediction(src, dst, np.zeros(n, np.uint8))
print(base, hwm())
"""


def peak_mb(src: Path, dst: Path, n: int) -> tuple[float, float]:
    out = subprocess.run(
        [sys.executable, "-c", PEAK, str(src), str(dst), str(n)],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    base, peak = map(float, out.stdout.split())
    return base, peak


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=5_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    n = args.points
    rows = []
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
                lambda s=src, d=our_dst, i=idx: L.write_prediction(s, d, i),
                args.repeat,
            )
            base, peak = peak_mb(src, our_dst, n)
            rows.append((suffix, t_raw_r, t_our_r, t_raw_rw, t_our_rw, base, peak))
    mpts = n / 1e6
    lines = [
        f"# railseg.io.las vs laspy ({n:,} points, best of {args.repeat})",
        "",
        "| file | laspy read (xyz f64 + class) | railseg read_tile (validated) | ratio "
        "| laspy read+write | railseg write_prediction | ratio | chunked pass peak RSS (MB) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for sfx, rr, orr, rrw, orw, base, peak in rows:
        lines.append(
            f"| {sfx} | {rr:.2f} s ({mpts / rr:.1f} Mpt/s) | {orr:.2f} s | {orr / rr:.2f}x "
            f"| {rrw:.2f} s ({mpts / rrw:.1f} Mpt/s) | {orw:.2f} s | {orw / rrw:.2f}x "
            f"| {peak:.0f} (interpreter+imports {base:.0f}) |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    out = ROOT / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "io.md").write_text(text)


if __name__ == "__main__":
    main()
