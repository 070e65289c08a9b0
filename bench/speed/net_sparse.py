"""The network's time by points, not by area: the same points in one tile and over 100 km.

    python -m bench.speed.net_sparse [--points 2_000_000] [--span 100_000] [--threads 1]

Draws ``--points`` seeded points (uniform x, y, heights 0-30 m, random intensities), places
the same draws in a 200 m tile, along a ``--span`` m corridor ``--width`` m wide, and over a
``--span`` m square, and times
``OnnxSegmenter.predict`` with the shipped ALS model on each, side by side in this process.
Along the corridor a 45 m block holds some hundreds of points: the blocks run packed, many
to one onnxruntime call (``railseg.net.runtime.PACK_BELOW``). Over the square nearly every
point is alone in its block, too sparse to show a railway (``MIN_BLOCK_POINTS``): those are
labelled other unrun; the square is also timed with every block run, packed. A small sample
of the square is also run block by block, as before packing, for the per-point cost of that
path. Prints one markdown table, with the ratios to the tile's time.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import railseg
from railseg.net import runtime
from railseg.net.runtime import OnnxSegmenter


def draws(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) unit-square x, y and heights 0-30 m; uint16 intensities."""
    rng = np.random.default_rng(seed)
    xyz = np.column_stack([rng.random(n), rng.random(n), rng.uniform(0.0, 30.0, n)])
    return xyz, rng.integers(500, 20_000, n).astype(np.uint16)


def placed(unit: np.ndarray, span: float, width: float | None = None) -> np.ndarray:
    """The unit draws stretched over a ``span`` m square, or a ``span`` by ``width`` m strip
    (a corridor survey)."""
    return unit * [span, span if width is None else width, 1.0]


def timed(seg: OnnxSegmenter, xyz: np.ndarray, intensity: np.ndarray) -> dict[str, float]:
    """Wall time of one predict and its stages (s)."""
    seg.timings = dict.fromkeys(seg.timings, 0.0)
    t0 = time.perf_counter()
    seg.predict(xyz, intensity)
    wall = time.perf_counter() - t0
    return {"wall": wall, **seg.timings}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=2_000_000)
    ap.add_argument("--span", type=float, default=100_000.0, help="m, the spread case")
    ap.add_argument("--dense", type=float, default=200.0, help="m, the tile case")
    ap.add_argument("--width", type=float, default=30.0, help="m, the corridor's width")
    ap.add_argument("--unpacked", type=int, default=2_000, help="points of the old-path sample")
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args(argv)
    model = Path(railseg.__file__).parent / "models" / "als.onnx"
    seg = OnnxSegmenter(model, threads=a.threads, preset="als")
    unit, intensity = draws(a.points)
    km = a.span / 1000
    dense = timed(seg, placed(unit, a.dense), intensity)
    corridor = timed(seg, placed(unit, a.span, a.width), intensity)
    square = timed(seg, placed(unit, a.span), intensity)
    skipped = seg.skipped
    floor, runtime.MIN_BLOCK_POINTS = runtime.MIN_BLOCK_POINTS, 0
    try:
        packed = timed(seg, placed(unit, a.span), intensity)
        m = a.unpacked
        below, runtime.PACK_BELOW = runtime.PACK_BELOW, 0
        try:
            alone = timed(seg, placed(unit[:m], a.span), intensity[:m])
        finally:
            runtime.PACK_BELOW = below
    finally:
        runtime.MIN_BLOCK_POINTS = floor
    rows = [
        (f"{a.points:,} points in a {a.dense:g} m tile", dense, a.points),
        (f"the same along a {km:g} km x {a.width:g} m corridor", corridor, a.points),
        (
            f"the same over a {km:g} km square ({skipped:,} points in too sparse blocks)",
            square,
            a.points,
        ),
        (f"the same over the {km:g} km square, every block run (packed)", packed, a.points),
        (f"{m:,} of them over the {km:g} km square, block by block (before packing)", alone, m),
    ]
    print(f"| case | wall s | features | tables | onnx | us/point |  (threads {a.threads})")
    print("|---|---|---|---|---|---|")
    for name, t, n in rows:
        cells = " | ".join(f"{t[k]:.2f}" for k in ("wall", "features", "tables", "onnx"))
        print(f"| {name} | {cells} | {t['wall'] / n * 1e6:.1f} |")
    print()
    for name, t in (("corridor", corridor), ("square", square), ("square, all run", packed)):
        print(f"{name} / tile: {t['wall'] / dense['wall']:.2f}x (target: within 3x)")


if __name__ == "__main__":
    main()
