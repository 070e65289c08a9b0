"""Peak memory per stage of a tile run, and of the whole run, by points and by area.

    python -m bench.speed.memory [--points 10_000_000] [--data DIR]

Stage figures (read, classify, write) are tracemalloc peaks in one process (numpy reports
its buffers to tracemalloc); the whole run is the peak RSS of a fresh ``railseg segment``
process. The area cases scatter 1,000 points over 10 and 100 km. Appends to
``bench/results/memory.md``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from bench import paths

# VmHWM of this process's own memory map: ru_maxrss would carry over the RSS that the parent
# (a large pytest process) had when it forked this child (Linux keeps it across exec).
PEAK = """
import sys
from railseg.cli import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
hwm = [ln for ln in open("/proc/self/status") if ln.startswith("VmHWM")][0]
print(int(hwm.split()[1]) // 1024)
"""


def big_tile(data: Path, points: int) -> Path:
    """A synthetic tile of about ``points`` points at 40 pts/m2 (generated once)."""
    from synthetic.tiles import generate_tiles

    size = float(min(500.0, np.sqrt(points / 40.0)))
    src = data / f"mem_{points}" / "tile_000_input.las"
    if not src.exists():
        generate_tiles(src.parent, tiles=1, seed=11, size=size, density=40.0, laz=False)
    return src


def run_peak_mb(src: Path, dst: Path) -> int:
    args = ["segment", str(src), str(dst), "--no-progress"]
    r = subprocess.run([sys.executable, "-c", PEAK, *args], capture_output=True, text=True)
    return int(r.stdout.split()[-1])


def stages(src: Path, dst: Path) -> dict[str, float]:
    """tracemalloc peak (MB) of each stage, with what the earlier stages still hold."""
    from railseg.config import Settings
    from railseg.io.las import read_tile, write_prediction
    from railseg.segment_tile import classify_tile

    out, settings = {}, Settings()
    tracemalloc.start()
    tile = read_tile(src)
    out["read (xyz, codes, records)"] = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.reset_peak()
    indices, probs = classify_tile(tile, settings)
    out["classify (peak incl. the tile)"] = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.reset_peak()
    write_prediction(tile, dst, indices, probs)
    out["write (peak incl. tile + labels)"] = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    out["points"] = len(tile)
    return out


def scatter(path: Path, n: int, span_m: float) -> Path:
    from railseg.io.las import write_points

    rng = np.random.default_rng(0)
    xyz = np.column_stack([rng.uniform(0, span_m, (n, 2)), rng.uniform(0, 30, n)])
    write_points(path, xyz + [500000.0, 5700000.0, 0.0], classification=np.ones(n, np.uint8))
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=10_000_000)
    ap.add_argument("--data", type=Path, default=paths.DATA)
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for km in (10, 100):
            src = scatter(tmp / f"scatter_{km}km.laz", 1000, km * 1000.0)
            rows.append((f"1,000 points over {km} km x {km} km", run_peak_mb(src, tmp / "o.laz")))
        src = big_tile(a.data, a.points)
        t0 = time.perf_counter()
        whole = run_peak_mb(src, tmp / "big.las")
        seconds = time.perf_counter() - t0
        st = stages(src, tmp / "big2.las")
    n = int(st.pop("points"))
    lines = [
        f"## python -m bench.speed.memory, {time.strftime('%Y-%m-%d %H:%M')}",
        "",
        "| case | peak |",
        "|---|---|",
        *(f"| {case}: whole `railseg segment` run, RSS | {mb} MB |" for case, mb in rows),
        f"| {n / 1e6:.1f} M-point tile: whole run, RSS ({seconds:.0f} s) | {whole} MB |",
        *(f"| {n / 1e6:.1f} M-point tile: {k}, tracemalloc | {v:.0f} MB |" for k, v in st.items()),
        "",
    ]
    text = "\n".join(lines)
    print(text)
    out = paths.RESULTS / "memory.md"
    out.write_text(text)


if __name__ == "__main__":
    main()
