"""The markdown report of ``bench/scale.py`` (``bench/results/scale.md``)."""

from __future__ import annotations

_RUNS = ("serial", "workers1", "workers2")
CLASSES = {"rail": 10, "contact": 14, "catenary": 64, "mast": 15}  # name -> LAS code scored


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
        if "serial_loads" in s:
            pairs = {k: zip(s[k + "_all"], s[k + "_loads"], strict=True) for k in _RUNS}
            runs = [f"{k} " + ", ".join(f"{w} ({ld})" for w, ld in v) for k, v in pairs.items()]
            out += ["", "Every run, wall s (1-minute load after it): " + "; ".join(runs) + "."]
        if "cli_serial" in s:
            cli = {k: ", ".join(f"{w} ({ld})" for w, ld in zip(s[k + "_all"], s[k + "_loads"],
                   strict=True)) for k in ("cli_serial", "cli_workers2")}  # fmt: skip
            out += ["", f"`railseg segment` in a fresh process each time: serial "
                    f"{s['cli_serial']:.1f} s, `--workers 2` {s['cli_workers2']:.1f} s: "
                    f"**{s['cli_serial'] / s['cli_workers2']:.2f}×** (every run: serial "
                    f"{cli['cli_serial']}; `--workers 2` {cli['cli_workers2']})."]  # fmt: skip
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
        if "grid_b20_all" in b:
            out += [
                f"Every run (s): buffered {b['grid_b20_all']}, unbuffered {b['grid_b0_all']}.",
                "",
            ]
        if "breakdown" in b:
            k = b["breakdown"]
            out += [
                f"One sub-tile (t0_00, {k['own_points']:,} points, {k['neighbours']} neighbours, "
                f"{k['context_points']:,} context points), best of 3: read own "
                f"{k['read_own']:.2f} s, read neighbours {k['read_neighbours']:.2f} s decoding "
                "each",
            ]
            if "read_neighbours_held" in k:
                own = k["read_own"] + k["classify_own"] + k["write"]
                floor = (k["read_own"] + k["classify_with_context"] + k["write"]) / own
                out[-1] += (
                    f" ({k['read_neighbours_first']:.2f} s keeping their border strips, "
                    f"{k['read_neighbours_held']:.2f} s from strips already held)"
                )
                tail = (
                    f", write {k['write']:.2f} s. With the neighbours' points free, the buffered "
                    f"tile would still take {floor:.2f}× the unbuffered one (the classification "
                    "of the context points alone)."
                )
            else:
                tail = "."
            out[-1] += (
                f", classify own {k['classify_own']:.2f} s, classify with context "
                f"{k['classify_with_context']:.2f} s{tail}"
            )
            out.append("")
    if "catalog" in r:
        c = r["catalog"]
        n = c["brute_n"]
        out += [
            f"## Catalogue: {c['tiles']:,} tiles of 500 m (headers only), load {c['load']}",
            "",
            f"`railseg.catalog.index` {c['index_s']:.1f} s (every header read, one CRS checked); "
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
