"""The markdown report of ``bench.speed.scale`` (``bench/results/scale.md``)."""

from __future__ import annotations

_RUNS = {
    "serial": "serial, in-process",
    "serial_1core": "serial, pinned to 1 core",
    "workers1": "`--workers 1` (process pool)",
    "workers2": "`--workers 2` (process pool)",
    "dask2": "`--workers 2 --scheduler local` (Dask LocalCluster)",
}
CLASSES = {"rail": 10, "contact": 14, "catenary": 64, "mast": 15}  # name -> LAS code scored


def markdown(r: dict) -> str:
    """The figures as markdown (parts not run yet are left out)."""
    out = ["# Survey scale (`python -m bench.speed.scale`)", ""]
    if "speed" in r:
        out += _speed(r["speed"])
    if "buffer" in r:
        out += _buffer(r["buffer"])
    if "sweep" in r:
        out += _sweep(r["sweep"])
    if "catalog" in r:
        c = r["catalog"]
        n = c["brute_n"]
        out += [
            f"## Catalogue: {c['tiles']:,} tiles of 500 m (headers only), load {c['load']}",
            "",
            f"`railseg.survey.catalog.index` {c['index_s']:.1f} s (every header read, one CRS "
            "checked); "
            f"every tile's neighbours within 20 m {c['neighbours_s']:.2f} s (at most "
            f"{c['most_neighbours']}); duplicates {c['duplicates_s']:.2f} s. On the first {n:,} "
            f"tiles: grid index {c[f'grid_{n}_s']:.2f} s against {c[f'brute_{n}_s']:.1f} s for "
            f"the former all-pairs search (same answer: {c['same_answer']}).",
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
        out += _edges(r["edges"])
    return "\n".join(out)


_GRIDS = {
    "grid": "12 sub-tiles of 100 m (3 tiles of 200 m cut 2 × 2)",
    "big": "4 tiles of 500 m (one 500 m tile at 30 pts/m² mirrored 2 × 2)",
    "big1": "the same 4 tiles of 500 m, `--workers 1` (one pool worker, one thread)",
}


_SHORT = {"grid": "100 m", "big": "500 m", "big1": "500 m in one worker"}


def _buffer(b: dict) -> list[str]:
    d = b.get("buffer", 20.0)
    out = [
        f"## Buffer overhead ({d:g} m, the default, against `--buffer 0`, serial unless marked)",
        "",
        f"Load {b['load_at_start']} → {b['load_at_end']}; best of the runs (interleaved).",
        "",
        "| tiles | buffer m | wall s | ratio | CPU s | ratio | points classified, ratio |",
        "|---|---|---|---|---|---|---|",
    ]
    every = []
    for g, label in _GRIDS.items():
        for w in sorted({d, 20.0, 10.0, 0.0}, reverse=True):
            k = f"{g}_b{w:g}"
            if f"{g}_cpu_b{w:g}" not in b:
                continue
            bold = "**" if w == d else ""
            cpu = b[f"{g}_cpu_b{w:g}"]
            out.append(
                f"| {label} | {w:g} | {b[k]:.1f} | {bold}{b[k] / b[f'{g}_b0']:.2f}×{bold} | "
                f"{cpu:.1f} | {bold}{cpu / b[f'{g}_cpu_b0']:.2f}×{bold} | "
                f"{b[f'{g}_points_b{w:g}']:.2f}× |"
            )
            if k + "_loads" in b:
                runs = ", ".join(
                    f"{x} ({ld})" for x, ld in zip(b[k + "_all"], b[k + "_loads"], strict=True)
                )
                every.append(f"{_SHORT[g]} {w:g} m: {runs}")
    out += [
        f"| 40 tiles of 100 m with no neighbours (headers only) | {d:g} | "
        f"{b[f'als40_b{d:g}']:.1f} | {b['als40_ratio']:.2f}× | | | 1.00× |",
        "",
    ]
    if every:
        out += ["Every run, wall s (1-minute load after it): " + "; ".join(every) + ".", ""]
    for key, what in (("breakdown", "One 100 m sub-tile"), ("big_breakdown", "One 500 m tile")):
        if key in b:
            out += [_breakdown(b[key], d, what), ""]
    return out


def _breakdown(k: dict, d: float, what: str) -> str:
    own = k["read_own"] + k["classify_own"] + k["write"]
    floor = (k["read_own"] + k["classify_with_context"] + k["write"]) / own
    first = (
        k["read_own"] + k["read_neighbours_first"] + k["classify_with_context"] + k["write"]
    ) / own
    line = (
        f"{what} at {d:g} m ({k.get('tile', 't0_00.laz')}, {k['own_points']:,} points, "
        f"{k['neighbours']} neighbours, {k['context_points']:,} context points), best of the "
        f"runs: read own {k['read_own']:.2f} s; read the neighbours' points "
    )
    if "read_neighbours_all_fields" in k:
        line += (
            f"{k['read_neighbours_all_fields']:.2f} s decoding every field, "
            f"{k['read_neighbours']:.2f} s decoding x, y, z and the code, "
        )
    else:
        line += f"{k['read_neighbours']:.2f} s decoding each, "
    line += (
        f"{k['read_neighbours_first']:.2f} s keeping their border strips, "
        f"{k['read_neighbours_held']:.2f} s from strips already held"
    )
    if "remember_own_strip" in k:
        line += f" (keeping the tile's own strip: {k['remember_own_strip']:.2f} s)"
    line += (
        f"; classify own {k['classify_own']:.2f} s, with context "
        f"{k['classify_with_context']:.2f} s; write {k['write']:.2f} s. Buffered / unbuffered "
        f"from these stages: {first:.2f}× when the neighbours are decoded for this tile, "
        f"{floor:.2f}× when their strips are held (the classification of the context alone)."
    )
    return line


def _speed(s: dict) -> list[str]:
    out = [
        f"## Speed-up: {s['tiles']} tiles of 100 m at 20 pts/m², {s['points']:,} points",
        "",
        f"1-minute load average {s['load_at_start']} at the start (waited "
        f"{s['waited_min']} min), {s['load_at_end']} at the end; best of the runs. CPU s: "
        "the driver's and every worker's (pool, fork server and cluster start included).",
        "",
        "| run | wall s | s in the run (no pool start) | CPU s | speed-up (wall) |",
        "|---|---|---|---|---|",
    ]
    runs = [k for k in _RUNS if k in s]
    for k in runs:
        cpu = s.get(k + "_cpu", float("nan"))
        out.append(
            f"| {_RUNS[k]} | {s[k]:.1f} | {s[k + '_in_run']:.1f} | {cpu:.1f} | "
            f"{s['serial'] / s[k]:.2f}× |"
        )
    every = [
        f"{k} "
        + ", ".join(f"{w} ({ld})" for w, ld in zip(s[k + "_all"], s[k + "_loads"], strict=True))
        for k in runs
    ]
    out += ["", "Every run, wall s (1-minute load after it): " + "; ".join(every) + "."]
    if "cli_serial" in s:
        cli = {
            k: ", ".join(
                f"{w} ({ld})" for w, ld in zip(s[k + "_all"], s[k + "_loads"], strict=True)
            )
            for k in ("cli_serial", "cli_workers2")
        }
        out += [
            "",
            f"`railseg segment` in a fresh process each time: serial "
            f"{s['cli_serial']:.1f} s, `--workers 2` {s['cli_workers2']:.1f} s: "
            f"**{s['cli_serial'] / s['cli_workers2']:.2f}×** (every run: serial "
            f"{cli['cli_serial']}; `--workers 2` {cli['cli_workers2']}).",
        ]
    out += [
        "",
        f"Speed-up on 2 workers: **{s['speedup']:.2f}×** wall "
        f"({s['speedup_in_run']:.2f}× without the pool's start; target ≥ 1.7×); "
        f"outputs byte-identical to serial: {s['identical']}.",
        "",
    ]
    return out


def _edges(e: dict) -> list[str]:
    buffers = e.get("buffers", [20.0, 0.0])
    out = [
        "## Edge IoU: 3 held-out tiles of 200 m (seed 2040) cut 2 × 2",
        "",
        f"Points within 10 m of a cut line ({e['points_near_cut']:,}), truth code 0 "
        "ignored, pooled over the tiles.",
        "",
        "| run | " + " | ".join(CLASSES) + " |",
        "|---|" + "---|" * len(CLASSES),
    ]
    out.append("| uncut tiles | " + " | ".join(_num(e["uncut"][c]) for c in CLASSES) + " |")
    for b in buffers:
        cells = [_num(e[f"b{b:g}"][c]) for c in CLASSES]
        out.append(f"| grid, `--buffer {b:g}` | " + " | ".join(cells) + " |")
    truth = e.get("truth_near_cut", {})
    out.append(
        "| truth points there | "
        + " | ".join(f"{truth[c]:,}" if c in truth else "?" for c in CLASSES)
        + " |"
    )
    have = [c for c in CLASSES if e["uncut"][c] is not None]
    out.append("")
    for b in buffers:
        k = f"b{b:g}"
        diff = ", ".join(f"{c} {e[k][c] - e['uncut'][c]:+.3f}" for c in have)
        out.append(
            f"`--buffer {b:g}` against uncut: {diff}; largest difference "
            f"**{max(abs(e[k][c] - e['uncut'][c]) for c in have):.3f}** (target ≤ 0.01 with the "
            f"buffer); same label as the uncut run on {100 * e['agree_' + k]:.2f} % of these "
            "points."
        )
        out.append("")
    return out


def _sweep(w: dict) -> list[str]:
    out = [
        f"## Buffer width sweep (tuning tiles, seed {w['seed']}: 3 of 200 m cut 2 × 2)",
        "",
        f"IoU within 10 m of the cuts ({w['points_near_cut']:,} points), worst class against "
        "the uncut tiles and against the 20 m run; serial seconds of the 12 sub-tiles, best of "
        "the runs, as a ratio to `--buffer 0`.",
        "",
        "| buffer m | " + " | ".join(CLASSES) + " | worst vs uncut | worst vs 20 m | "
        "points classified | wall | CPU |",
        "|---|" + "---|" * (len(CLASSES) + 5),
    ]
    have = [c for c in CLASSES if w["uncut"][c] is not None]
    for b in sorted(w["buffers"]):
        k = f"b{b:g}"
        vs20 = max(abs(w[k][c] - w["b20"][c]) for c in have)
        cells = [_num(w[k][c]) for c in CLASSES]
        out.append(
            f"| {b:g} | " + " | ".join(cells) + f" | {w['worst_' + k]:.3f} | {vs20:.3f} | "
            f"{w['points_ratio_' + k]:.2f}× | {w['wall_' + k] / w['wall_b0']:.2f}× | "
            f"{w['cpu_' + k] / w['cpu_b0']:.2f}× |"
        )
    cells = [_num(w["uncut"][c]) for c in CLASSES]
    out += ["| uncut | " + " | ".join(cells) + " | | | | | |", ""]
    loads = sorted({ld for b in w["buffers"] for ld in w[f"loads_b{b:g}"]})
    out += [f"1-minute load after the runs: {loads[0]}-{loads[-1]}.", ""]
    return out


def _num(v: float | None) -> str:
    return "–" if v is None else f"{v:.3f}"
