"""Speed and memory of the segmentation network, side by side with what it is compared to.

    python -m bench.speed.net [--als FILE.onnx] [--scan FILE.onnx] [--threads 2] [--memory] \
        [--data DIR]

1. onnxruntime beside torch eager on the same block (features and tables built once);
2. ALS end to end (read -> features + tables + onnxruntime -> write) on a ~2.2M-point synthetic
   tile, beside the classical pipeline (read -> classify -> write) on the same tile, interleaved;
3. one 64x1024 train-LiDAR scan: median ms over repeated runs;
4. ``--memory``: peak RSS (VmHWM) of a child process predicting a >= 10M-point tile
   (shifted copies of the bench tile).

Without ``--als``/``--scan`` an untrained model of the preset is exported. The ALS time depends
on the weights (the second block grid runs where the first saw a railway, and the masts found
are completed up their column), so the README's figures are with the shipped models. Writes
``bench/results/net.md``.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench import paths

DATA = paths.DATA / "net_bench"
SIZE_M, DENSITY = 260.0, 33.0  # the tile of bench.speed.classical: about 2.2 M points


def bench_tile(data: Path) -> Path:
    """A ~2.2M-point LAS tile (260 m at 33 pts/m2, two tracks), generated once."""
    from synthetic.als import generate_tiles

    las = data / "tile_000_input.las"
    if not las.exists():
        generate_tiles(data, tiles=1, seed=1, size=SIZE_M, density=DENSITY, n_tracks=2, laz=False)
    return las


def bench_scan(data: Path) -> Path:
    """The first scan of a 1 s synthetic trip (64 x 1024 beams), generated once."""
    trip = data / "trip"
    scan = trip / "velodyne" / "000000.bin"
    if not scan.exists():
        cmd = [sys.executable, "-m", "synthetic", "trip", str(trip), "--seed", "3"]
        subprocess.run([*cmd, "--duration", "1", "--overwrite"], check=True, cwd=paths.ROOT)
    return scan


def untrained(preset: str, data: Path) -> Path:
    """An exported, untrained model of ``preset`` (cached)."""
    from railseg.net.export import export_onnx
    from railseg.net.inputs import point_features
    from railseg.net.model import PRESETS, build_model, model_tables

    cfg = PRESETS[preset]
    digest = hashlib.sha1(cfg.model_dump_json().encode()).hexdigest()[:8]
    path = data / f"{preset}_untrained_{digest}.onnx"  # a new file when the preset changes
    if not path.exists():
        x = np.random.default_rng(0).uniform(-10, 10, (2000, 3)).astype(np.float32)
        export_onnx(build_model(cfg), path, {"feats": point_features(x), **model_tables(cfg, x)})
    return path


def _median(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def torch_vs_ort(model: Path, tile: Path, threads: int) -> dict:
    """One block of the tile: torch eager (the folded network) beside onnxruntime."""
    import torch

    from railseg.io.las import read_tile
    from railseg.net.blocks import block_index
    from railseg.net.inputs import crop_offset, point_features
    from railseg.net.model import build_model, folded, model_tables
    from railseg.net.runtime import OnnxSegmenter

    torch.set_num_threads(threads)
    seg = OnnxSegmenter(model, threads=threads)
    xyz = read_tile(tile, keep_records=False).local_xyz()
    idx = block_index(xyz, seg.cfg.block_m, seg.cfg.overlap_m)[0]
    p = xyz[idx].astype(np.float64)
    local = (p - crop_offset(p, seg.cfg.preset)).astype(np.float32)
    feats = point_features(local)
    tabs = model_tables(seg.cfg, local)
    net = folded(build_model(seg.cfg))  # the exported graph's structure (speed only)
    tt = {k: torch.from_numpy(v) for k, v in tabs.items()}
    ft = torch.from_numpy(feats)
    with torch.no_grad():
        t_torch, _ = _median(lambda: net(ft, **tt), 3)
    t_ort, _ = _median(lambda: seg.session.run(["logits"], {"feats": feats, **tabs}), 3)
    return {"points": len(idx), "torch_s": t_torch, "ort_s": t_ort}


def als_end_to_end(model: Path, tile: Path, threads: int, out: Path) -> dict:
    """Interleaved runs: classical read -> classify -> write, net read -> predict -> masts
    completed up their column -> write, and ``--method auto``'s read -> teacher + network +
    agreement -> write."""
    from railseg.classical import classify
    from railseg.classical.config import ClassicalConfig
    from railseg.config import Settings
    from railseg.io.las import read_tile, write_prediction
    from railseg.net.columns import complete_masts
    from railseg.net.runtime import OnnxSegmenter
    from railseg.segment_tile import classify_tile

    seg = OnnxSegmenter(model, threads=threads, preset="als")
    settings = Settings()
    settings.net = settings.net.model_copy(update={"model": model, "threads": threads})
    keys = ("classical", "net", "net_predict", "classical_cpu", "net_cpu", "auto")
    res: dict[str, list[float]] = {k: [] for k in keys}
    n = 0
    for _ in range(2):
        t0, c0 = time.perf_counter(), time.process_time()
        t = read_tile(tile)
        idx, probs = classify(t.local_xyz(), t.classification, ClassicalConfig())
        write_prediction(t, out / "classical.las", idx, probs)
        res["classical"].append(time.perf_counter() - t0)
        res["classical_cpu"].append(time.process_time() - c0)
        seg.timings = dict.fromkeys(seg.timings, 0.0)
        t0, c0 = time.perf_counter(), time.process_time()
        t = read_tile(tile)
        t1 = time.perf_counter()
        idx, probs = seg.predict_tile(t)
        res["net_predict"].append(time.perf_counter() - t1)
        idx = complete_masts(t.local_xyz(), probs, idx, settings.net.columns)
        write_prediction(t, out / "net.las", idx, probs)
        res["net"].append(time.perf_counter() - t0)
        res["net_cpu"].append(time.process_time() - c0)
        t0 = time.perf_counter()
        t = read_tile(tile)
        idx, probs = classify_tile(t, settings, "auto")
        write_prediction(t, out / "auto.las", idx, probs)
        res["auto"].append(time.perf_counter() - t0)
        n = len(t)
    stages = dict(seg.timings)
    return {"points": n, **{k: min(v) for k, v in res.items()}, "stages": stages}


def scan_latency(model: Path, scan: Path, threads: int, repeats: int = 20) -> dict:
    """Median wall times on one scan, interleaved: predict(), the whole ``segment-scans --method
    net`` default (network, pole verifier, portal merge) and the classical pole detector; the
    stage split of predict()."""
    from railseg.api.poles import labeller
    from railseg.classical.poles import detect_poles, read_scan
    from railseg.config import Settings
    from railseg.net.runtime import OnnxSegmenter

    pts = read_scan(scan)
    seg = OnnxSegmenter(model, threads=threads, preset="scan")
    full = labeller("net", model, Settings(), threads=threads)
    seg.predict(pts[:, :3], pts[:, 3])  # warm up
    full.label(pts)
    detect_poles(pts)
    seg.timings = dict.fromkeys(seg.timings, 0.0)
    times, whole, classical = [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        seg.predict(pts[:, :3], pts[:, 3])
        times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        full.label(pts)
        whole.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        detect_poles(pts)
        classical.append(time.perf_counter() - t0)
    stages = {k: v / repeats * 1e3 for k, v in seg.timings.items()}
    one = OnnxSegmenter(model, threads=1, preset="scan")
    cpu = []
    for _ in range(5):
        c0 = time.process_time()
        one.predict(pts[:, :3], pts[:, 3])
        cpu.append(time.process_time() - c0)
    return {
        "points": len(pts),
        "median_ms": statistics.median(times) * 1e3,
        "segment_scans_ms": statistics.median(whole) * 1e3,
        "classical_ms": statistics.median(classical) * 1e3,
        "stages_ms": stages,
        "cpu1_ms": min(cpu) * 1e3,
    }


def _vmhwm_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def memory_child(model: str, tile: str, copies: int, threads: int) -> None:
    """Predict ``copies`` shifted copies of the tile in one call; print points, s and peak MB."""
    from railseg.io.las import read_tile
    from railseg.net.runtime import OnnxSegmenter, tile_attributes

    t = read_tile(tile)
    xyz, attrs = t.local_xyz(), tile_attributes(t)
    side = int(np.ceil(np.sqrt(copies)))
    shifts = [(SIZE_M * (k % side), SIZE_M * (k // side), 0.0) for k in range(copies)]
    big = np.concatenate([xyz + np.float32(s) for s in shifts])
    big_attrs = {k: None if v is None else np.tile(v, copies) for k, v in attrs.items()}
    del t, xyz
    base = _vmhwm_mb()
    seg = OnnxSegmenter(model, threads=threads, preset="als")
    t0 = time.perf_counter()
    seg.predict(big, **big_attrs)
    print(len(big), time.perf_counter() - t0, base, _vmhwm_mb())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--als", type=Path)
    ap.add_argument("--scan", type=Path)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--memory", action="store_true")
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--memory-child", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.memory_child:
        memory_child(a.memory_child[0], a.memory_child[1], int(a.memory_child[2]), a.threads)
        return
    a.data.mkdir(parents=True, exist_ok=True)
    tile, scan = bench_tile(a.data), bench_scan(a.data)
    als = a.als or untrained("als", a.data)
    scan_model = a.scan or untrained("scan", a.data)
    load0 = os.getloadavg()[0]
    tv = torch_vs_ort(als, tile, a.threads)
    with tempfile.TemporaryDirectory(dir=a.data) as tmp:
        e2e = als_end_to_end(als, tile, a.threads, Path(tmp))
    sc = scan_latency(scan_model, scan, a.threads)
    mem = None
    if a.memory:
        cmd = [sys.executable, "-m", __spec__.name, "--threads", str(a.threads), "--memory-child"]
        r = subprocess.run(
            [*cmd, str(als), str(tile), "5"], capture_output=True, text=True, cwd=paths.ROOT
        )
        if r.returncode:
            sys.exit(r.stderr)
        mem = [float(v) for v in r.stdout.split()[-4:]]
    load1 = os.getloadavg()[0]
    report(a, tv, e2e, sc, mem, (load0, load1), als, scan_model)


def report(a, tv: dict, e2e: dict, sc: dict, mem, load, als: Path, scan_model: Path) -> None:
    n = e2e["points"]
    net_rate, cl_rate = n / e2e["net"], n / e2e["classical"]
    st = e2e["stages"]
    lines = [
        f"# Network speed and memory (`python -m bench.speed.net {' '.join(sys.argv[1:])}`)",
        "",
        f"Models: ALS `{als.name}`, scan `{scan_model.name}`; onnxruntime and torch at "
        f"{a.threads} threads; load average {load[0]:.1f} at the start, {load[1]:.1f} at the end "
        f"(2 cores shared: wall times vary with the load).",
        "",
        "| measure | figure |",
        "|---|---|",
        f"| torch eager, one block of {tv['points']:,} points | {tv['torch_s']:.2f} s |",
        f"| onnxruntime, same block | {tv['ort_s']:.2f} s "
        f"({tv['torch_s'] / tv['ort_s']:.1f}x faster) |",
        f"| ALS end to end (read, features, tables, onnxruntime, write), {n:,} points | "
        f"{e2e['net']:.2f} s, **{net_rate / 1e3:.0f}k points/s** (target >= 300k) |",
        f"| of which predict (features / tables / onnxruntime) | {e2e['net_predict']:.2f} s "
        f"({st['features']:.2f} / {st['tables']:.2f} / {st['onnx']:.2f} s) |",
        f"| classical pipeline end to end, same tile | {e2e['classical']:.2f} s, "
        f"{cl_rate / 1e3:.0f}k points/s |",
        f"| net / classical throughput (wall) | **{net_rate / cl_rate:.2f}** |",
        f"| `--method auto` end to end (teacher, network, agreement), same tile | "
        f"{e2e['auto']:.2f} s, {n / e2e['auto'] / 1e3:.0f}k points/s |",
        f"| CPU seconds, net / classical (load-independent) | {e2e['net_cpu']:.2f} / "
        f"{e2e['classical_cpu']:.2f} s: throughput ratio "
        f"**{e2e['classical_cpu'] / e2e['net_cpu']:.2f}** |",
        f"| one 64x1024 scan ({sc['points']:,} points), median of 20 | "
        f"**{sc['median_ms']:.1f} ms** (target <= 60) |",
        "| scan stages (features / tables / onnxruntime) | "
        + " / ".join(f"{sc['stages_ms'][k]:.1f}" for k in ("features", "tables", "onnx"))
        + " ms |",
        f"| the same scan through `segment-scans --method net` (network, pole verifier, portal "
        f"merge), median of 20 | {sc['segment_scans_ms']:.1f} ms |",
        f"| the same scan through the classical pole detector, median of 20 (interleaved) | "
        f"{sc['classical_ms']:.1f} ms: the network takes "
        f"**{sc['median_ms'] / sc['classical_ms']:.1f}x** its time |",
        f"| one scan at 1 thread, CPU time (best of 5) | {sc['cpu1_ms']:.1f} ms |",
    ]
    if mem:
        pts, secs, base, peak = mem
        lines.append(
            f"| peak RSS predicting {int(pts):,} points (5 shifted copies) | "
            f"**{peak / 1024:.2f} GB** "
            f"(inputs alone {base / 1024:.2f} GB; {secs:.1f} s, {pts / secs / 1e3:.0f}k points/s) |"
        )
    lines += [
        "",
        "The machine is shared by several sessions, so wall times carry the load; the ratios "
        "to the classical pipeline (run interleaved on the same tile) and the CPU times are "
        "the stable figures. The classical pipeline reaches 1.46 M points/s end to end on a "
        "quiet machine (README), so the net's quiet figure is about the throughput ratio times "
        "that. Models are untrained unless `--als`/`--scan` are given. The ALS network runs "
        "its second block grid where the first saw a railway, and completes the masts it "
        "found, so its time depends on the weights: the figures quoted in the README are "
        "with the shipped models.",
    ]
    text = "\n".join(lines) + "\n"
    out = paths.RESULTS / "net.md"
    out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
