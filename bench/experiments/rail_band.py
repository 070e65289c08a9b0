"""Would widening the network's rails by geometry raise rail IoU? A check of the idea.

Rail points the ALS network misses lie mostly 0.08-0.2 m below the rail top and about 0.13 m
beside the rail points it finds (rail foot hits and footprints that mix rail and ballast). This
relabels as rail every point the network calls other that lies within ``lat`` m (horizontal)
of a predicted rail point and between ``dz`` m below and 0.03 m above the highest predicted
rail point within 0.3 m, for a grid of ``lat`` and ``dz``, and prints the pooled rail IoU of
each against the network's own.

    python -m bench.experiments.rail_band --model railseg/models/als.onnx \\
        --tiles bench/data/dev_7301 bench/data/exp16_test_7300
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from bench.paths import ROOT
from railseg.classes import IGNORE_INDEX, OTHER, RAIL
from railseg.io.las import read_tile
from railseg.net.runtime import OnnxSegmenter
from railseg.net.sources import list_tiles, read_als_truth

LATS = (0.05, 0.08, 0.1, 0.12)
DZS = (-0.1, -0.15, -0.2)


def counts(truth: np.ndarray, rail: np.ndarray) -> np.ndarray:
    """(true positives, false negatives, false positives) of the rail class."""
    r, ign = truth == RAIL, truth == IGNORE_INDEX
    return np.array([(r & rail).sum(), (r & ~rail).sum(), (rail & ~r & ~ign).sum()])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, default=ROOT / "railseg/models/als.onnx")
    ap.add_argument("--tiles", type=Path, nargs="+", required=True)
    a = ap.parse_args()
    seg = OnnxSegmenter(a.model, threads=2, preset="als")
    base = np.zeros(3, np.int64)
    grid = {(lat, dz): np.zeros(3, np.int64) for lat in LATS for dz in DZS}
    for folder in a.tiles:
        for tp in list_tiles(folder, truth=True):
            tile = read_tile(tp.with_name(tp.name.replace(".laz", "_input.laz")), keep_records=True)
            pred = seg.predict_tile(tile)[0]
            truth = read_als_truth(tp)
            xyz, t = truth.xyz, truth.labels
            rail = pred == RAIL
            base += counts(t, rail)
            if not rail.any():
                continue
            tree, rz = cKDTree(xyz[rail, :2]), xyz[rail, 2]
            cand = np.flatnonzero(pred == OTHER)
            d, _ = tree.query(xyz[cand, :2], distance_upper_bound=max(LATS))
            cand, d = cand[np.isfinite(d)], d[np.isfinite(d)]
            top = np.array([rz[tree.query_ball_point(xyz[c, :2], 0.3)].max() for c in cand])
            dz = xyz[cand, 2] - top if len(cand) else np.zeros(0)
            for (lat, lo), acc in grid.items():
                wide = rail.copy()
                wide[cand[(d <= lat) & (dz >= lo) & (dz <= 0.03)]] = True
                acc += counts(t, wide)
    iou = lambda c: c[0] / max(c.sum(), 1)  # noqa: E731
    print(f"network rail IoU {iou(base):.3f}")
    for (lat, lo), acc in grid.items():
        print(f"widened within {lat:.2f} m, down to {lo:+.2f} m: {iou(acc):.3f}")


if __name__ == "__main__":
    main()
