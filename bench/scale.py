"""Survey-scale figures: speed-up on Dask, buffer overhead, memory per worker, resume, edges.

    python bench/scale.py                          # every part, results to bench/results/scale.md
    python bench/scale.py --parts edges,memory     # some parts; earlier parts' figures are kept
    python bench/scale.py --data /big/disk/scale --wait 20

Data (generated once under ``--data``, default ``bench/data/scale``): 40 synthetic tiles of
100 m at 20 pts/m² (seed 77) for the speed and resume parts; one 200 m tile at 50 pts/m²
(seed 78) for memory; three held-out 200 m tiles (seed 2040, never used for tuning) cut into
2 x 2 sub-tiles for the edge study and the buffer overhead. Timed parts first wait (up to
``--wait`` minutes, polling every 60 s) for a 1-minute load average below 2.5, and record it.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
CLASSES = {"rail": 10, "contact": 14, "catenary": 64, "mast": 15}
PARTS = ("edges", "memory", "speed", "buffer", "resume")


def _gen(folder: Path, tiles: int, size: float, seed: int, density: float | None) -> Path:
    """Synthetic tiles in ``folder`` (kept when complete) and a folder of their inputs only."""
    from synthetic.als import generate_tiles

    if not (folder / f"tile_{tiles - 1:03d}_input.laz").is_file():
        generate_tiles(folder, tiles, seed, size=size, density=density, overwrite=True)
    inputs = folder.with_name(folder.name + "_inputs")
    if len(list(inputs.glob("*.laz"))) != tiles:
        shutil.rmtree(inputs, ignore_errors=True)
        inputs.mkdir()
        for k in range(tiles):
            os.link(folder / f"tile_{k:03d}_input.laz", inputs / f"tile_{k:03d}.laz")
    return inputs


def load() -> float:
    return round(os.getloadavg()[0], 2)


def wait_quiet(minutes: float, below: float = 2.5) -> dict:
    """Wait until the 1-minute load average is below ``below`` (at most ``minutes``)."""
    t0, seen = time.monotonic(), [load()]
    while seen[-1] >= below and time.monotonic() - t0 < minutes * 60:
        print(f"load {seen[-1]:.2f} >= {below}; waiting", flush=True)
        time.sleep(60)
        seen.append(load())
    return {"load_at_start": seen[-1], "waited_min": round((time.monotonic() - t0) / 60, 1)}


def timed(inp: Path, out: Path, **kw: object) -> tuple[float, object]:
    """Wall seconds of ``railseg segment inp out`` in this process (fresh output folder)."""
    from railseg.run import run_cli

    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    report = run_cli(inp, out, progress=False, **kw)
    return time.perf_counter() - t0, report


def same_bytes(a: Path, b: Path) -> bool:
    names = sorted(p.name for p in a.glob("*.laz"))
    return names == sorted(p.name for p in b.glob("*.laz")) and all(
        (a / n).read_bytes() == (b / n).read_bytes() for n in names
    )


def part_speed(data: Path, work: Path, wait: float) -> dict:
    inputs = _gen(data / "als40", 40, 100.0, 77, 20.0)
    res: dict = {"tiles": 40, **wait_quiet(wait)}
    configs = {"serial": {}, "workers1": {"workers": 1}, "workers2": {"workers": 2}}
    runs: dict = {name: [] for name in configs}
    for _ in range(2):  # interleaved, so that each configuration sees the same load
        for name, kw in configs.items():
            runs[name].append(timed(inputs, work / name, **kw))
    for name in configs:
        res[name] = min(w for w, _ in runs[name])
        res[name + "_in_run"] = min(r.seconds for _, r in runs[name])  # no cluster start
        res[name + "_all"] = [round(w, 2) for w, _ in runs[name]]
        res["points"] = runs[name][0][1].points
        print(name, res[name + "_all"], flush=True)
    res["speedup"] = res["serial"] / res["workers2"]
    res["speedup_in_run"] = res["serial_in_run"] / res["workers2_in_run"]
    res["identical"] = same_bytes(work / "serial", work / "workers2")
    res["load_at_end"] = load()
    return res


def part_buffer(data: Path, work: Path, wait: float) -> dict:
    grid = edge_grid(data)["grid"]
    res: dict = {**wait_quiet(wait)}
    for b in (20.0, 0.0):
        runs = [timed(grid, work / f"b{b:g}", buffer=b)[0] for _ in range(2)]
        res[f"grid_b{b:g}"] = min(runs)
    res["grid_ratio"] = res["grid_b20"] / res["grid_b0"]
    res["grid_points_ratio"] = context_ratio(grid, 20.0)
    res["breakdown"] = breakdown(grid / "t0_00.laz", 20.0)
    inputs = _gen(data / "als40", 40, 100.0, 77, 20.0)  # apart: only the headers are extra
    for b in (20.0, 0.0):
        res[f"als40_b{b:g}"] = timed(inputs, work / f"a{b:g}", buffer=b)[0]
    res["als40_ratio"] = res["als40_b20"] / res["als40_b0"]
    res["load_at_end"] = load()
    return res


def breakdown(src: Path, buffer: float, reps: int = 3) -> dict:
    """Seconds (best of ``reps``) of one tile's stages, without and with its neighbours."""
    from railseg.batch import neighbour_table, tile_infos
    from railseg.config import load_settings
    from railseg.io.buffer import read_buffer
    from railseg.io.las import read_tile
    from railseg.segment import classify_points

    near = neighbour_table([], buffer, tile_infos(sorted(src.parent.glob("*.laz"))))[src]
    settings = load_settings(None)
    times: dict = {}

    def clock(key: str, fn: object, *args: object) -> object:
        t0 = time.perf_counter()
        out = fn(*args)
        times[key] = min(times.get(key, 1e9), time.perf_counter() - t0)
        return out

    for _ in range(reps):
        tile = clock("read_own", read_tile, src)
        h = tile.header
        xyz, codes = clock("read_neighbours", read_buffer, list(near), h.mins, h.maxs, buffer)
        own, own_codes = tile.local_xyz(), tile.classification
        ctx = np.concatenate([own, (xyz - tile.origin).astype(np.float32)])
        both = np.concatenate([own_codes, codes])
        clock("classify_own", classify_points, own, own_codes, settings, "classical")
        clock("classify_with_context", classify_points, ctx, both, settings, "classical")
    times["own_points"], times["context_points"] = len(own), len(codes)
    times["neighbours"] = len(near)
    return times


def context_ratio(folder: Path, buffer: float) -> float:
    """(own + neighbours' points within ``buffer``) / own points, over a folder's tiles."""
    from railseg.batch import neighbour_table, tile_infos
    from railseg.io.buffer import read_buffer

    infos = tile_infos(sorted(folder.glob("*.laz")))
    near = neighbour_table([], buffer, infos)
    own = sum(t.points for t in infos)
    ctx = sum(len(read_buffer(list(near[t.path]), t.mins, t.maxs, buffer)[1]) for t in infos)
    return (own + ctx) / own


_PEAK = """
import sys, time
from pathlib import Path
from railseg.batch import TileJob, process_tile
from railseg.config import load_settings
def kb(key):
    return int(next(l for l in open('/proc/self/status') if l.startswith(key)).split()[1])
base = kb('VmHWM')
t0 = time.perf_counter()
r = process_tile(TileJob(Path(sys.argv[1]), Path(sys.argv[2]), load_settings(None), 'classical'))
print(base, kb('VmHWM'), r.points, time.perf_counter() - t0, r.ok)
"""


def _worker_hwm() -> int:
    with open("/proc/self/status") as f:
        return int(next(ln for ln in f if ln.startswith("VmHWM")).split()[1])


def part_memory(data: Path, work: Path) -> dict:
    """Peak RSS (VmHWM) of one tile in a fresh process, and of Dask worker processes."""
    from dask.distributed import Client, LocalCluster

    from railseg.batch import TileJob, process_tile
    from railseg.config import load_settings

    src = _gen(data / "mem", 1, 200.0, 78, 50.0) / "tile_000.laz"
    work.mkdir(parents=True, exist_ok=True)
    out = subprocess.run([sys.executable, "-c", _PEAK, str(src), str(work / "one.laz")],
                         capture_output=True, text=True, check=True, cwd=ROOT).stdout  # fmt: skip
    base, peak, points, seconds, _ = out.split()
    res = {"points": int(points), "fresh_import_mb": int(base) / 1024,
           "fresh_peak_mb": int(peak) / 1024, "tile_seconds": float(seconds)}  # fmt: skip
    settings = load_settings(None)
    jobs = [TileJob(src, work / f"w{k}.laz", settings, "classical") for k in range(4)]
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=40)  # fmt: skip
    with Client(cluster) as client:
        results = client.gather(client.map(process_tile, jobs, pure=False))
        assert all(r.ok for r in results), [r.error for r in results]
        hwm = client.run(_worker_hwm)
    cluster.close()
    res["worker_peak_mb"] = sorted(v / 1024 for v in hwm.values())
    return res


def edge_grid(data: Path) -> dict:
    """The held-out tiles, uncut (rewritten) and cut into 2 x 2 sub-tiles, with the masks."""
    import laspy

    from railseg.io.las import write_points

    folder = data / "edge"
    _gen(folder, 3, 200.0, 2040, None)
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


def _subrun(inp: Path, out: Path, kill_at: int = 0) -> tuple[float, str]:
    """Wall seconds of ``python -m railseg segment`` in a fresh process (SIGKILL at
    ``kill_at`` tiles recorded as done, when given) and its stderr."""
    from railseg.manifest import NAME

    def done() -> int:
        try:
            tiles = json.loads((out / NAME).read_text())["tiles"]
        except (OSError, ValueError, KeyError):
            return 0
        return sum(v["status"] == "done" for v in tiles.values())

    cmd = [sys.executable, "-m", "railseg", "segment", str(inp), str(out), "--no-progress"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)  # fmt: skip
    if kill_at:
        while done() < kill_at and proc.poll() is None:
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
    err = proc.communicate()[1]
    return time.perf_counter() - t0, err


def part_resume(data: Path, work: Path, wait: float) -> dict:
    inputs = _gen(data / "als40", 40, 100.0, 77, 20.0)
    res: dict = {**wait_quiet(wait)}
    for d in ("full", "killed"):
        shutil.rmtree(work / d, ignore_errors=True)
    res["full"], _ = _subrun(inputs, work / "full")
    res["killed_after"], _ = _subrun(inputs, work / "killed", kill_at=20)
    res["resumed"], err = _subrun(inputs, work / "killed")
    skipped = re.search(r"up to date \(skipped\)\s*│\s*(\d+)", err)
    res["skipped"] = int(skipped.group(1)) if skipped else -1
    res["fraction"] = res["resumed"] / res["full"]
    res["identical"] = same_bytes(work / "full", work / "killed")
    res["load_at_end"] = load()
    return res


def markdown(r: dict) -> str:
    """The figures as markdown (parts not run yet are left out)."""
    out = ["# Survey scale (`python bench/scale.py`)", ""]
    if "speed" in r:
        s = r["speed"]
        out += [
            f"## Speed-up: {s['tiles']} tiles of 100 m at 20 pts/m², {s['points']:,} points",
            "",
            f"1-minute load average {s['load_at_start']} at the start (waited "
            f"{s['waited_min']} min), {s['load_at_end']} at the end; best of the runs.",
            "",
            "| run | wall s | s in the run (no cluster start) | speed-up (wall) |",
            "|---|---|---|---|",
        ]
        for k, label in (("serial", "serial, in-process"), ("workers1", "`--workers 1`"),
                         ("workers2", "`--workers 2`")):  # fmt: skip
            out.append(f"| {label} | {s[k]:.1f} | {s[k + '_in_run']:.1f} | "
                       f"{s['serial'] / s[k]:.2f}× |")  # fmt: skip
        out += ["", f"Speed-up on 2 workers: **{s['speedup']:.2f}×** wall "
                f"({s['speedup_in_run']:.2f}× without the cluster's start; target ≥ 1.7×); "
                f"outputs byte-identical to serial: {s['identical']}.", ""]  # fmt: skip
    if "buffer" in r:
        b = r["buffer"]
        out += [
            "## Buffer overhead (20 m against `--buffer 0`, serial)",
            "",
            f"Load {b['load_at_start']} → {b['load_at_end']}.",
            "",
            "| tiles | buffered s | unbuffered s | ratio | points classified, ratio |",
            "|---|---|---|---|---|",
            f"| 12 sub-tiles of 100 m (3 tiles of 200 m cut 2 × 2) | {b['grid_b20']:.1f} | "
            f"{b['grid_b0']:.1f} | **{b['grid_ratio']:.2f}×** | {b['grid_points_ratio']:.2f}× |",
            f"| 40 tiles of 100 m with no neighbours (headers only) | {b['als40_b20']:.1f} | "
            f"{b['als40_b0']:.1f} | {b['als40_ratio']:.2f}× | 1.00× |",
            "",
        ]
        if "breakdown" in b:
            k = b["breakdown"]
            out += [
                f"One sub-tile (t0_00, {k['own_points']:,} points, {k['neighbours']} neighbours, "
                f"{k['context_points']:,} context points), best of 3: read own "
                f"{k['read_own']:.2f} s, read neighbours {k['read_neighbours']:.2f} s (each "
                f"neighbour is decoded whole), classify own {k['classify_own']:.2f} s, classify "
                f"with context {k['classify_with_context']:.2f} s.",
                "",
            ]
    if "memory" in r:
        m = r["memory"]
        workers = ", ".join(f"{v:.0f}" for v in m["worker_peak_mb"])
        out += [
            f"## Memory per worker: a 200 m × 200 m tile at 50 pts/m² ({m['points']:,} points)",
            "",
            f"- one tile in a fresh process: peak RSS (VmHWM) **{m['fresh_peak_mb']:.0f} MB** "
            f"({m['fresh_import_mb']:.0f} MB after imports), {m['tile_seconds']:.1f} s",
            f"- Dask LocalCluster, 2 workers × 1 thread, 4 such tiles: VmHWM per worker "
            f"**{workers} MB** (target ≤ 2 GB)",
            "",
        ]
    if "resume" in r:
        s = r["resume"]
        out += [
            "## Resume after SIGKILL at 50 % (40 tiles, serial, fresh processes)",
            "",
            f"Load {s['load_at_start']} → {s['load_at_end']}. Full run {s['full']:.1f} s; killed "
            f"after 20 tiles were recorded ({s['killed_after']:.1f} s); the rerun skipped "
            f"{s['skipped']} and took {s['resumed']:.1f} s: **{100 * s['fraction']:.0f} %** of "
            f"the full run (target ≤ 55 %); outputs byte-identical: {s['identical']}.",
            "",
        ]
    if "edges" in r:
        e = r["edges"]
        out += [
            "## Edge IoU: 3 held-out tiles of 200 m (seed 2040) cut 2 × 2",
            "",
            f"Points within 10 m of a cut line ({e['points_near_cut']:,}), truth code 0 "
            "ignored, pooled over the tiles.",
            "",
            "| run | " + " | ".join(CLASSES) + " |",
            "|---|" + "---|" * len(CLASSES),
        ]
        for k, label in (("uncut", "uncut tiles"), ("b20", "grid, `--buffer 20`"),
                         ("b0", "grid, `--buffer 0`")):  # fmt: skip
            cells = [_num(e[k][c]) for c in CLASSES]
            out.append(f"| {label} | " + " | ".join(cells) + " |")
        truth = e.get("truth_near_cut", {})
        out.append(
            "| truth points there | "
            + " | ".join(f"{truth[c]:,}" if c in truth else "?" for c in CLASSES)
            + " |"
        )
        have = [c for c in CLASSES if e["uncut"][c] is not None]
        d20 = max(abs(e["b20"][c] - e["uncut"][c]) for c in have)
        d0 = {c: e["b0"][c] - e["uncut"][c] for c in have}
        out += [
            "",
            f"Buffered against uncut: largest difference **{d20:.3f}** (target ≤ 0.01); same "
            f"label as the uncut run on {100 * e['agree_b20']:.2f} % of these points. "
            "Unbuffered against uncut: "
            + ", ".join(f"{c} {v:+.3f}" for c, v in d0.items())
            + f"; same label on {100 * e['agree_b0']:.2f} %.",
            "",
        ]
    return "\n".join(out)


def _num(v: float | None) -> str:
    return "–" if v is None else f"{v:.3f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=ROOT / "bench" / "data" / "scale")
    ap.add_argument("--parts", default=",".join(PARTS))
    ap.add_argument("--wait", type=float, default=20.0, help="minutes to wait for a quiet machine")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "scale.md")
    args = ap.parse_args()
    work = args.data / "work"
    store = args.data / "results.json"
    results = json.loads(store.read_text()) if store.is_file() else {}
    for part in args.parts.split(","):
        print(f"== {part} (load {load()})", flush=True)
        if part == "edges":
            results[part] = part_edges(args.data, work / "edges")
        elif part == "memory":
            results[part] = part_memory(args.data, work / "memory")
        elif part in ("speed", "buffer", "resume"):
            fn = {"speed": part_speed, "buffer": part_buffer, "resume": part_resume}[part]
            results[part] = fn(args.data, work / part, args.wait)
        else:
            raise SystemExit(f"unknown part {part!r}; choose from {', '.join(PARTS)}")
        store.write_text(json.dumps(results, indent=1))
        args.out.write_text(markdown(results))
        print(json.dumps(results[part], indent=1), flush=True)
    print(markdown(results))


if __name__ == "__main__":
    main()
