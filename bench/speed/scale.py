"""Survey-scale figures: speed-up (process pool, Dask), buffer overhead and width, memory per
worker, resume, edges.

    python -m bench.speed.scale                       # every part, to bench/results/scale.md
    python -m bench.speed.scale --parts edges,memory  # some parts; earlier parts' figures kept
    python -m bench.speed.scale --data /big/disk/scale --wait 20

Data (generated once under ``--data``, default ``bench/data/scale``): 40 synthetic tiles of
100 m at 20 pts/m² (seed 77) for the speed and resume parts; one 200 m tile at 50 pts/m²
(seed 78) for memory; three held-out 200 m tiles (seed 2040, never used for tuning) cut into
2 x 2 sub-tiles for the edge study and the buffer overhead; one 500 m tile at 30 pts/m² (seed
2060) mirrored into a 2 x 2 grid of 500 m tiles for the buffer overhead at survey size; three
more (seed 2050) cut the same way for the sweep of buffer widths that tunes the default; 10,000
tiles of 500 m with 20 points each for the catalogue. Timed runs record CPU seconds too (the
driver's, and every worker's through the fork server or the cluster's processes). Timed parts
first wait (up to ``--wait`` minutes, polling every 60 s) for a 1-minute load average below
1.5, and record it; ``--reps`` runs of each setting are interleaved and the best is kept,
with the load after every run.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from bench.paths import DATA, RESULTS, ROOT
from bench.speed.scale_common import (
    breakdown,
    context_ratio,
    gen_tiles,
    mirror_grid,
    part_catalog,
    timed,
    timed_cpu,
)
from bench.speed.scale_edges import edge_grid, part_edges, part_sweep
from bench.speed.scale_report import markdown

BIG_SEED = 2060  # the 500 m tile mirrored into a 2 x 2 grid (a seed of its own, not tuned on)
PARTS = ("edges", "memory", "speed", "buffer", "resume", "catalog", "sweep")


def load() -> float:
    return round(os.getloadavg()[0], 2)


def wait_quiet(minutes: float, below: float = 1.5) -> dict:
    """Wait until the 1-minute load average is below ``below`` (at most ``minutes``)."""
    t0, seen = time.monotonic(), [load()]
    while seen[-1] >= below and time.monotonic() - t0 < minutes * 60:
        print(f"load {seen[-1]:.2f} >= {below}; waiting", flush=True)
        time.sleep(60)
        seen.append(load())
    return {"load_at_start": seen[-1], "waited_min": round((time.monotonic() - t0) / 60, 1)}


def same_bytes(a: Path, b: Path) -> bool:
    names = sorted(p.name for p in a.glob("*.laz"))
    return names == sorted(p.name for p in b.glob("*.laz")) and all(
        (a / n).read_bytes() == (b / n).read_bytes() for n in names
    )


def part_speed(data: Path, work: Path, wait: float, reps: int = 2) -> dict:
    inputs = gen_tiles(data / "als40", 40, 100.0, 77, 20.0)
    res: dict = {"tiles": 40, **wait_quiet(wait)}
    configs: dict = {"serial": {}, "serial_1core": {"one_core": True}}
    configs.update(workers1={"workers": 1}, workers2={"workers": 2})
    configs["dask2"] = {"workers": 2, "scheduler": "local"}
    runs: dict = {name: [] for name in configs}
    for _ in range(reps):  # interleaved, so that each configuration sees the same load
        for name, kw in configs.items():
            runs[name].append(timed_cpu(inputs, work / name, **kw))
    for name in configs:
        best = min(runs[name], key=lambda r: r["wall"])
        res[name] = best["wall"]
        res[name + "_in_run"] = min(r["in_run"] for r in runs[name])  # no pool/cluster start
        res[name + "_cpu"] = min(r["cpu"] for r in runs[name])
        res[name + "_all"] = [round(r["wall"], 2) for r in runs[name]]
        res[name + "_cpu_all"] = [round(r["cpu"], 2) for r in runs[name]]
        res[name + "_loads"] = [r["load"] for r in runs[name]]  # 1-minute load after each run
        res["points"] = best["points"]
        print(
            name,
            res[name + "_all"],
            "cpu",
            res[name + "_cpu_all"],
            "load after each",
            res[name + "_loads"],
            flush=True,
        )
    cli: dict = {"cli_serial": (), "cli_workers2": ("--workers", "2")}  # fresh processes
    for _ in range(reps):
        for name, extra in cli.items():
            shutil.rmtree(work / name, ignore_errors=True)
            res.setdefault(name + "_all", []).append(
                round(_subrun(inputs, work / name, 0, *extra)[0], 2)
            )
            res.setdefault(name + "_loads", []).append(load())
    for name in cli:
        res[name] = min(res[name + "_all"])
    res["speedup"] = res["serial"] / res["workers2"]
    res["speedup_in_run"] = res["serial_in_run"] / res["workers2_in_run"]
    res["identical"] = all(same_bytes(work / "serial", work / k) for k in configs)
    res["load_at_end"] = load()
    return res


def part_buffer(data: Path, work: Path, wait: float, reps: int = 2) -> dict:
    """The default buffer (and 20 m and 10 m) against ``--buffer 0``, serial, wall and CPU, on
    the 100 m sub-tiles of the edge grid, and the default against 0 on a 2 x 2 grid of 500 m
    tiles (the issue's survey tiles), serial and in one pool worker (one thread)."""
    from railseg.survey.batch import tile_infos
    from railseg.survey.config import RunConfig

    default = RunConfig().buffer
    res: dict = {"buffer": default, **wait_quiet(wait)}
    points = functools.cache(lambda grid, b: context_ratio(grid, b) if b else 1.0)
    big = mirror_grid(data / "big500", BIG_SEED)
    grids = {
        "grid": (edge_grid(data)["grid"], (default, 20.0, 10.0, 0.0), {}),
        "big": (big, (default, 0.0), {}),
        "big1": (big, (default, 0.0), {"workers": 1}),
    }
    for name, (grid, widths, kw) in grids.items():
        runs: dict = {b: [] for b in dict.fromkeys(widths)}
        for _ in range(reps):  # interleaved, so that all see the same load
            for b in runs:
                runs[b].append(timed_cpu(grid, work / f"{name}{b:g}", buffer=b, **kw))
                print(
                    name, b, round(runs[b][-1]["wall"], 2), "load", runs[b][-1]["load"], flush=True
                )
        for b in runs:
            res[f"{name}_b{b:g}"] = min(r["wall"] for r in runs[b])
            res[f"{name}_cpu_b{b:g}"] = min(r["cpu"] for r in runs[b])
            res[f"{name}_b{b:g}_all"] = [round(r["wall"], 2) for r in runs[b]]
            res[f"{name}_cpu_b{b:g}_all"] = [round(r["cpu"], 2) for r in runs[b]]
            res[f"{name}_b{b:g}_loads"] = [r["load"] for r in runs[b]]
            res[f"{name}_points_b{b:g}"] = points(grid, b)
        res[f"{name}_ratio"] = res[f"{name}_b{default:g}"] / res[f"{name}_b0"]
        res[f"{name}_cpu_ratio"] = res[f"{name}_cpu_b{default:g}"] / res[f"{name}_cpu_b0"]
        res[f"{name}_points_ratio"] = res[f"{name}_points_b{default:g}"]
        res[f"{name}_tiles"] = len(list(grid.glob("*.laz")))
        res[f"{name}_own_points"] = sum(t.points for t in tile_infos(sorted(grid.glob("*.laz"))))
    res["big_seed"], res["big_size"], res["big_density"] = BIG_SEED, 500.0, 30.0
    res["breakdown"] = breakdown(grids["grid"][0] / "t0_00.laz", default)
    res["big_breakdown"] = breakdown(big / "m00.laz", default)
    inputs = gen_tiles(data / "als40", 40, 100.0, 77, 20.0)  # apart: only the headers are extra
    for b in (default, 0.0):
        res[f"als40_b{b:g}"] = timed(inputs, work / f"a{b:g}", buffer=b)[0]
    res["als40_ratio"] = res[f"als40_b{default:g}"] / res["als40_b0"]
    res["load_at_end"] = load()
    return res


_PEAK = """
import sys, time
from pathlib import Path
from railseg.survey.batch import TileJob, process_tile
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

    from railseg.config import load_settings
    from railseg.survey.batch import TileJob, process_tile

    src = gen_tiles(data / "mem", 1, 200.0, 78, 50.0) / "tile_000.laz"
    work.mkdir(parents=True, exist_ok=True)
    out = subprocess.run(
        [sys.executable, "-c", _PEAK, str(src), str(work / "one.laz")],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    ).stdout
    base, peak, points, seconds, _ = out.split()
    res = {
        "points": int(points),
        "fresh_import_mb": int(base) / 1024,
        "fresh_peak_mb": int(peak) / 1024,
        "tile_seconds": float(seconds),
    }
    settings = load_settings(None)
    jobs = [TileJob(src, work / f"w{k}.laz", settings, "classical") for k in range(4)]
    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    )
    with Client(cluster) as client:
        results = client.gather(client.map(process_tile, jobs, pure=False))
        assert all(r.ok for r in results), [r.error for r in results]
        hwm = client.run(_worker_hwm)
    cluster.close()
    res["worker_peak_mb"] = sorted(v / 1024 for v in hwm.values())
    return res


def _subrun(inp: Path, out: Path, kill_at: int = 0, *extra: str) -> tuple[float, str]:
    """Wall seconds of ``python -m railseg segment`` (with ``extra`` options) in a fresh
    process (SIGKILL at ``kill_at`` tiles recorded as done, when given) and its stderr."""
    from railseg.survey.manifest import NAME

    def done() -> int:
        try:
            tiles = json.loads((out / NAME).read_text())["tiles"]
        except (OSError, ValueError, KeyError):
            return 0
        return sum(v["status"] == "done" for v in tiles.values())

    cmd = [sys.executable, "-m", "railseg", "segment", str(inp), str(out), "--no-progress", *extra]
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    if kill_at:
        while done() < kill_at and proc.poll() is None:
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
    err = proc.communicate()[1]
    return time.perf_counter() - t0, err


def part_resume(data: Path, work: Path, wait: float) -> dict:
    inputs = gen_tiles(data / "als40", 40, 100.0, 77, 20.0)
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DATA / "scale")
    ap.add_argument("--parts", default=",".join(PARTS))
    ap.add_argument("--wait", type=float, default=20.0, help="minutes to wait for a quiet machine")
    ap.add_argument("--reps", type=int, default=2, help="interleaved runs of each timed setting")
    ap.add_argument("--out", type=Path, default=RESULTS / "scale.md")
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
        elif part in ("speed", "buffer"):
            fn = {"speed": part_speed, "buffer": part_buffer}[part]
            results[part] = fn(args.data, work / part, args.wait, args.reps)
        elif part == "resume":
            results[part] = part_resume(args.data, work / part, args.wait)
        elif part == "catalog":
            results[part] = part_catalog(args.data)
        elif part == "sweep":
            results[part] = part_sweep(args.data, work / "sweep", reps=args.reps)
        else:
            raise SystemExit(f"unknown part {part!r}; choose from {', '.join(PARTS)}")
        store.write_text(json.dumps(results, indent=1))
        args.out.write_text(markdown(results))
        print(json.dumps(results[part], indent=1), flush=True)
    print(markdown(results))


if __name__ == "__main__":
    main()
