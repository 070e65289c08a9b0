"""The edge study of ``bench.speed.scale``: IoU near the cuts of a 2 x 2 grid, with and
without the buffer, against the uncut tiles; and the sweep of buffer widths that chose the
default, on tiles of another seed (2050) than the held-out ones (2040) the edge part reports."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from bench.speed.scale_common import context_ratio, gen_tiles, timed, timed_cpu
from bench.speed.scale_report import CLASSES

HELD_OUT, TUNING = 2040, 2050  # tile seeds: the edge part reports on one, the sweep chose on one
SWEEP = (0.0, 5.0, 8.0, 10.0, 12.0, 15.0, 20.0)


def edge_grid(data: Path, seed: int = HELD_OUT) -> dict:
    """Three 200 m tiles of ``seed``, uncut (rewritten) and cut into 2 x 2 sub-tiles, with the
    masks."""
    import laspy

    from railseg.io.las import write_points

    folder = data / ("edge" if seed == HELD_OUT else f"edge{seed}")
    gen_tiles(folder, 3, 200.0, seed, None)
    uncut, grid = folder.with_name(folder.name + "_uncut"), folder.with_name(folder.name + "_grid")
    tiles = []
    for k in range(3):
        meta = json.loads((folder / f"tile_{k:03d}.json").read_text())
        las = laspy.read(folder / f"tile_{k:03d}_input.laz")
        truth = np.asarray(laspy.read(folder / f"tile_{k:03d}.laz").classification)
        xyz = np.column_stack([las.x, las.y, las.z])
        cx, cy = np.asarray(meta["origin"][:2]) + meta["size_m"] / 2
        quads = {
            f"t{k}_{i}{j}": ((xyz[:, 0] >= cx) == i) & ((xyz[:, 1] >= cy) == j)
            for i in (0, 1)
            for j in (0, 1)
        }
        tiles.append({"name": f"t{k}", "xyz": xyz, "truth": truth, "cut": (cx, cy), "quads": quads})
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


def part_edges(data: Path, work: Path, buffers: tuple[float, ...] | None = None) -> dict:
    """IoU within 10 m of the cuts of the held-out grid, per buffer (default: the configured
    one, the former 20 m and 0), against the uncut tiles."""
    from railseg.survey.config import RunConfig

    g = edge_grid(data)
    buffers = buffers or tuple(dict.fromkeys((RunConfig().buffer, 20.0, 0.0)))
    timed(g["uncut"], work / "uncut", buffer=0.0)
    for b in buffers:
        timed(g["grid"], work / f"grid_b{b:g}", buffer=b)
    return {"seed": HELD_OUT, **edge_scores(g, work, buffers)}


def edge_scores(g: dict, work: Path, buffers: tuple[float, ...]) -> dict:
    """IoU near the cuts of ``work``/uncut and each ``work``/grid_b<buffer> (outputs there)."""
    import laspy

    runs = ["uncut", *(f"b{b:g}" for b in buffers)]
    pooled: dict = {k: ([], []) for k in runs}
    agree: dict = {k: [] for k in runs[1:]}
    for t in g["tiles"]:
        preds = {
            "uncut": np.asarray(laspy.read(work / "uncut" / f"{t['name']}.laz").classification)
        }
        for b in runs[1:]:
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
    res: dict = {k: iou(np.concatenate(p), np.concatenate(tr)) for k, (p, tr) in pooled.items()}
    res["buffers"] = list(buffers)
    res["points_near_cut"] = int(sum(len(a) for a in agree[runs[1]]))
    truth = np.concatenate(pooled["uncut"][1])
    res["truth_near_cut"] = {c: int((truth == v).sum()) for c, v in CLASSES.items()}
    for b in agree:
        res[f"agree_{b}"] = float(np.concatenate(agree[b]).mean())
        have = [c for c in CLASSES if res["uncut"][c] is not None]
        res[f"worst_{b}"] = max(abs(res[b][c] - res["uncut"][c]) for c in have)
    return res


def part_sweep(data: Path, work: Path, seed: int = TUNING, reps: int = 2) -> dict:
    """Edge IoU and serial wall / CPU seconds of the grid of ``seed`` per buffer width
    (``reps`` interleaved runs, best kept), against the uncut tiles and ``--buffer 0``."""
    g = edge_grid(data, seed)
    timed(g["uncut"], work / "uncut", buffer=0.0)
    runs: dict = {b: [] for b in SWEEP}
    for _ in range(reps):
        for b in SWEEP:
            runs[b].append(timed_cpu(g["grid"], work / f"grid_b{b:g}", buffer=b))
    res = {"seed": seed, **edge_scores(g, work, SWEEP[1:] + SWEEP[:1])}
    for b in SWEEP:
        res[f"wall_b{b:g}"] = min(r["wall"] for r in runs[b])
        res[f"cpu_b{b:g}"] = min(r["cpu"] for r in runs[b])
        res[f"loads_b{b:g}"] = [r["load"] for r in runs[b]]
        res[f"points_ratio_b{b:g}"] = context_ratio(g["grid"], b) if b else 1.0
    return res
