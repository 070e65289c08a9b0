"""Out-of-distribution scan-pole quality: sensor family, mounting, intensity convention and mast
design x method, with ``shared/external/scans`` beside them (measured, never fitted).

    python -m bench.generalization --scans                       # every family
    python -m bench.generalization --scans --families vlp-16 external --models NEW.onnx

Each family is a short synthetic trip (generated on first use into ``bench/data/ood_scans/``,
from seeds no training or selection run reads) that differs from the default trip in one
respect: another sensor preset, an extreme mounting, another intensity convention, or one
mast design only. ``external`` is ``shared/external/scans``: another generator's 120-degree
unit on a 1524 mm network (its README: measure, never fit). For each family the table gives
the classical detector and every model given (default: the shipped ``scan.onnx``), each with
its own pole verifier (``MODEL.verify.json`` beside it, else the shipped one) and the portal
merge, as ``segment-scans --method net`` runs them: mast point IoU, pole precision and
recall (``railseg.scans.pole_scores``). Written to ``bench/results/generalization_scans.md``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from bench.paths import DATA, ROOT, write_report
from bench.quality.scan_poles import Score
from railseg.api.poles import labeller
from railseg.scans.labels import read_bin

#: name -> generator options of a 4 s trip (seeds 8100-8199: no training or selection run).
FAMILIES: dict[str, list[str]] = {
    "os1-128 (default)": ["--seed", "8100"],
    "vlp-16": ["--seed", "8101", "--sensor", "vlp-16"],
    "hdl-32e": ["--seed", "8102", "--sensor", "hdl-32e"],
    "at128 raster": ["--seed", "8103", "--sensor", "at128"],
    "avia rosette": ["--seed", "8104", "--sensor", "avia"],
    "os1-64 front, rear hidden": ["--seed", "8105", "--sensor", "os1-64-front"],
    "generic 120 deg at 2.0 m": ["--seed", "8106", "--sensor", "generic", "--sensor-height-m", "2"],
    "mount 1.5 m, pitch -10": [
        "--seed",
        "8107",
        "--sensor-height-m",
        "1.5",
        "--sensor-pitch-deg",
        "-10",
    ],
    "mount 4 m, pitch +5": ["--seed", "8108", "--sensor-height-m", "4", "--sensor-pitch-deg", "5"],
    "raw intensity": ["--seed", "8109", "--intensity-convention", "raw"],
    "0-65535 intensity": ["--seed", "8110", "--intensity-convention", "uint16"],
    "masts: lattice": ["--seed", "8111", "--mast-designs", "lattice"],
    "masts: concrete": ["--seed", "8112", "--mast-designs", "concrete"],
    "masts: portal": ["--seed", "8113", "--mast-designs", "portal"],
    "masts: head-span": ["--seed", "8114", "--mast-designs", "head_span"],
    "look-alikes, randomised": ["--seed", "8115", "--randomise"],
}
EXTERNAL = ROOT.parent / "shared" / "external" / "scans"
SHIPPED = ROOT / "railseg" / "models" / "scan.onnx"


def family_trip(name: str, duration: float) -> Path:
    """The trip folder of a family (generated on first use)."""
    if name == "external":
        return EXTERNAL
    slug = "".join(c if c.isalnum() else "_" for c in name).strip("_")
    folder = DATA / "ood_scans" / f"{slug}_{duration:g}s"
    if not (folder / "velodyne").is_dir():
        cmd = [
            sys.executable,
            "-m",
            "synthetic",
            "trip",
            str(folder),
            "--duration",
            f"{duration:g}",
        ]
        subprocess.run([*cmd, "--no-progress", *FAMILIES[name]], check=True, cwd=ROOT)
    return folder


def score_trip(trip: Path, label) -> Score:
    """One method's pooled scores over every scan of ``trip`` (``label``: scan -> labels)."""
    out = Score()
    for scan in sorted((trip / "velodyne").glob("*.bin")):
        pts = read_bin(scan)
        truth = np.fromfile(trip / "labels" / f"{scan.stem}.label", dtype=np.uint32)
        t0 = time.perf_counter()
        pred = label(pts)
        out.add(pts[:, :3], truth, pred, 1e3 * (time.perf_counter() - t0))
    return out


def cell(s: Score) -> str:
    iou = s.inter / s.union if s.union else float("nan")
    return f"{iou:.2f} / {s.poles.precision:.2f} / {s.poles.recall:.2f}"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--families", nargs="*", default=[*FAMILIES, "external"])
    ap.add_argument("--models", nargs="*", type=Path, default=[SHIPPED])
    ap.add_argument("--duration", type=float, default=4.0, help="seconds of each family's trip")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--name", default="generalization_scans")
    a = ap.parse_args(argv)
    from railseg.config import Settings

    methods = {"classical": labeller("classical")}
    for m in a.models:  # each with its verifier (MODEL.verify.json beside it, else shipped)
        methods[m.name] = labeller("net", m, Settings(), threads=a.threads)
    given = sys.argv[2:] if argv is None else argv
    rows: dict[str, dict[str, Score]] = {}
    for fam in a.families:
        trip = family_trip(fam, a.duration)
        rows[fam] = {k: score_trip(trip, lab.label) for k, lab in methods.items()}
        print(f"{fam}: " + ", ".join(f"{k} {cell(v)}" for k, v in rows[fam].items()), flush=True)
    lines = [
        f"# {a.name}",
        "",
        f"`python -m bench.generalization --scans {' '.join(given)}`",
        "",
        "Mast point IoU / pole precision / pole recall per family (a pole: a mast instance with "
        ">= 10 points within 60 m; lamp and signal posts are not masts). Each model runs with "
        "its own verifier and the portal merge (`segment-scans --method net`). "
        f"{a.duration:g} s trips; `external` is shared/external/scans (measured, never fitted).",
        "",
        "| family | " + " | ".join(methods) + " |",
        "|---|" + "---|" * len(methods),
    ]
    for fam, got in rows.items():
        lines.append(f"| {fam} | " + " | ".join(cell(got[k]) for k in methods) + " |")
    write_report(a.name, lines)


if __name__ == "__main__":
    main()
