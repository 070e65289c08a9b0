"""Time read → classify → write on a ~2M-point tile, beside a plain laspy read + write.

    python -m bench.speed.classical [--variant robust] [--memory] [--data DIR]

Uses a synthetic tile cached under ``bench/data/`` (or ``--data``; LAS and LAZ copies).
``--memory`` also builds a >= 10M-point tile (shifted copies) and reports the peak RSS of
``infer.py`` on it (``/usr/bin/time -v``, or ``resource`` as a fallback). Appends to
``bench/results/classical.txt``.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import laspy
import numpy as np

from bench import paths

DATA = paths.DATA / "bench_classical_2m"
SIZE_M, DENSITY = 260.0, 33.0  # about 2.2 M points


def bench_tile() -> Path:
    """A ~2.2M-point LAS tile (260 m at 33 pts/m2, two tracks), generated once."""
    try:
        from synthetic.tiles import generate_tiles
    except ImportError:
        from synthetic.als import generate_tiles

    las = DATA / "tile_000_input.las"
    if not las.exists():
        generate_tiles(DATA, tiles=1, seed=1, size=SIZE_M, density=DENSITY, n_tracks=2, laz=False)
    laz = DATA / "tile_000_input.laz"
    if not laz.exists():
        laspy.read(las).write(laz)
    return las


def raw_io(src: Path, dst: Path) -> float:
    t0 = time.perf_counter()
    laspy.read(src).write(dst)
    return time.perf_counter() - t0


def railseg_run(src: Path, dst: Path, variant: str) -> tuple[float, float]:
    """Seconds end to end (what ``railseg segment`` runs per tile), and of classification."""
    from railseg.config import Settings
    from railseg.io.las import read_tile
    from railseg.segment_tile import classify_tile, segment_file

    settings = Settings()
    settings.classical.variant = variant
    t0 = time.perf_counter()
    segment_file(src, dst, settings)
    total = time.perf_counter() - t0
    tile = read_tile(src)
    t1 = time.perf_counter()
    classify_tile(tile, settings)
    return total, time.perf_counter() - t1


def big_tile(src: Path, points: int = 10_000_000) -> Path:
    """Shifted copies of ``src`` side by side, at least ``points`` points."""
    out = DATA / "tile_10m.las"
    if not out.exists():
        las = laspy.read(src)
        copies = -(-points // len(las.points))
        pts = []
        for k in range(copies):
            p = las.points.copy()
            p.x = np.asarray(las.x) + k * (SIZE_M + 10.0)
            pts.append(p.array)
        las.points = laspy.PackedPointRecord(np.concatenate(pts), las.header.point_format)
        las.update_header()
        las.write(out)
    return out


def peak_rss(src: Path, variant: str) -> float:
    """Peak resident memory (GB) of ``infer.py`` on ``src``, in a child process."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, str(paths.ROOT / "infer.py"), str(src), f"{tmp}/o.las"]
        cmd += ["--variant", variant, "--no-progress"]
        if Path("/usr/bin/time").exists():
            r = subprocess.run(["/usr/bin/time", "-v", *cmd], capture_output=True, text=True)
            line = [s for s in r.stderr.splitlines() if "Maximum resident" in s][0]
            return int(line.split(":")[1]) / 1e6
        subprocess.run(cmd, check=True)
        return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1e6


def main() -> None:
    global DATA
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variant", default="robust", choices=["robust", "seed"])
    ap.add_argument("--memory", action="store_true", help="also measure a 10M-point tile")
    ap.add_argument("--data", type=Path, default=DATA, help="cache of the benchmark tiles")
    args = ap.parse_args()
    DATA = args.data
    las = bench_tile()
    n = laspy.open(las).header.point_count
    railseg_run(las, DATA / "warm.las", args.variant)  # imports and caches
    lines = [f"classical {args.variant}, {n / 1e6:.2f} M points, {time.strftime('%Y-%m-%d')}"]
    for src in (las, las.with_suffix(".laz")):
        with tempfile.TemporaryDirectory() as tmp:
            raw = min(raw_io(src, Path(tmp) / f"raw{src.suffix}") for _ in range(2))
            ours, cls = min(
                railseg_run(src, Path(tmp) / f"o{src.suffix}", args.variant) for _ in range(2)
            )
        lines.append(
            f"{src.suffix}: laspy read+write {raw:.2f} s ({n / raw / 1e6:.2f} Mpts/s) | railseg "
            f"{ours:.2f} s ({n / ours / 1e6:.2f} Mpts/s, classify {cls:.2f} s = "
            f"{1e6 * cls / n:.2f} us/pt) | ratio {ours / raw:.1f}x raw I/O"
        )
    if args.memory:
        big = big_tile(las)
        m = laspy.open(big).header.point_count
        lines.append(
            f"peak RSS on {m / 1e6:.1f} M points (.las): {peak_rss(big, args.variant):.2f} GB"
        )
    text = "\n".join(lines)
    print(text)
    paths.RESULTS.mkdir(exist_ok=True)
    with open(paths.RESULTS / "classical.txt", "a") as f:
        f.write(text + "\n\n")


if __name__ == "__main__":
    main()
