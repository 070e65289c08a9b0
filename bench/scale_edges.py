"""The edge study of ``bench/scale.py``: IoU near the cuts of a 2 x 2 grid, with and
without the buffer, against the uncut tiles."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scale_common import gen_tiles, timed
from scale_report import CLASSES


def edge_grid(data: Path) -> dict:
    """The held-out tiles, uncut (rewritten) and cut into 2 x 2 sub-tiles, with the masks."""
    import laspy

    from railseg.io.las import write_points

    folder = data / "edge"
    gen_tiles(folder, 3, 200.0, 2040, None)
    uncut, grid = data / "edge_uncut", data / "edge_grid"
    tiles = []
    for k in range(3):
        meta = json.loads((folder / f"tile_{k:03d}.json").read_text())
        las = laspy.read(folder / f"tile_{k:03d}_input.laz")
        truth = np.asarray(laspy.read(folder / f"tile_{k:03d}.laz").classification)
        xyz = np.column_stack([las.x, las.y, las.z])
        cx, cy = np.asarray(meta["origin"][:2]) + meta["size_m"] / 2
        quads = {f"t{k}_{i}{j}": ((xyz[:, 0] >= cx) == i) & ((xyz[:, 1] >= cy) == j)
                 for i in (0, 1) for j in (0, 1)}  # fmt: skip
        tiles.append({"name": f"t{k}", "xyz": xyz, "truth": truth, "cut": (cx, cy),
                      "quads": quads})  # fmt: skip
        if not (grid / f"t{k}_11.laz").is_file():
            wkt = las.header.parse_crs().to_wkt()
            codes = np.asarray(las.classification)
            for d in (uncut, grid):
                d.mkdir(exist_ok=True)
            write_points(uncut / f"t{k}.laz", xyz, classification=codes, crs_wkt=wkt)
            for name, m in quads.items():
                write_points(grid / f"{name}.laz", xyz[m], classification=codes[m], crs_wkt=wkt)
    return {"uncut": uncut, "grid": grid, "tiles": tiles}


def iou(pred: np.ndarray, truth: np.ndarray) -> dict:
    """Per-class IoU of LAS codes (truth code 0 ignored; None where neither has the class)."""
    ok = truth != 0
    pred, truth = pred[ok], truth[ok]
    out = {}
    for c, v in CLASSES.items():
        union = ((pred == v) | (truth == v)).sum()
        out[c] = float(((pred == v) & (truth == v)).sum() / union) if union else None
    return out


def part_edges(data: Path, work: Path) -> dict:
    import laspy

    g = edge_grid(data)
    timed(g["uncut"], work / "uncut", buffer=0.0)
    timed(g["grid"], work / "grid_b20", buffer=20.0)
    timed(g["grid"], work / "grid_b0", buffer=0.0)
    pooled: dict = {k: ([], []) for k in ("uncut", "b20", "b0")}
    agree = {"b20": [], "b0": []}
    for t in g["tiles"]:
        preds = {
            "uncut": np.asarray(laspy.read(work / "uncut" / f"{t['name']}.laz").classification)
        }
        for b in ("b20", "b0"):
            p = np.zeros(len(t["truth"]), np.uint8)
            for name, m in t["quads"].items():
                p[m] = laspy.read(work / f"grid_{b}" / f"{name}.laz").classification
            preds[b] = p
        dx, dy = np.abs(t["xyz"][:, 0] - t["cut"][0]), np.abs(t["xyz"][:, 1] - t["cut"][1])
        near = (dx < 10) | (dy < 10)
        for k, p in preds.items():
            pooled[k][0].append(p[near])
            pooled[k][1].append(t["truth"][near])
        for b in agree:
            agree[b].append(preds[b][near] == preds["uncut"][near])
    res = {k: iou(np.concatenate(p), np.concatenate(tr)) for k, (p, tr) in pooled.items()}
    res["points_near_cut"] = int(sum(len(a) for a in agree["b20"]))
    truth = np.concatenate(pooled["uncut"][1])
    res["truth_near_cut"] = {c: int((truth == v).sum()) for c, v in CLASSES.items()}
    res["agree_b20"] = float(np.concatenate(agree["b20"]).mean())
    res["agree_b0"] = float(np.concatenate(agree["b0"]).mean())
    return res
