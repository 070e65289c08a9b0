"""Out-of-distribution ALS quality: survey family x method, and adapted-on x tested-on.

    python -m bench.generalization                        # every family, 3 min adaptations
    python -m bench.generalization --families uav-dense external --adapt-minutes 2
    python -m bench.generalization --families --extra bench/data/heldout_7400 --no-adapt
    python -m bench.generalization --scans ...   # scan poles (bench/generalization_scans.py)

Test families are folders of 3 synthetic tiles of 100 m, each drawn outside what the shipped
model trained on in one respect (generated here on first use, from seeds no training or
selection run reads), and ``external``: ``shared/external/als``, written by another generator
(measured, never fitted: only its ``_input`` files are read, by the rules and by ``adapt``).
For each family the table gives the pooled IoU per railway class of the classical rules, the
shipped network zero-shot, ``--method auto`` and a model adapted on that family's own input
tiles (``railseg adapt``, the truth never seen). The matrix gives the railway mIoU of the model
adapted on each family (rows) on every family (columns). Written to
``bench/results/generalization.md``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.paths import DATA, ROOT, write_report
from bench.quality.net import pooled
from railseg.classes import NAMES, RAILWAY_INDICES
from railseg.config import Settings
from railseg.segment_tile import classify_tile

#: name -> generator options (3 tiles of 100 m each).
FAMILIES: dict[str, list[str]] = {
    "helicopter": ["--seed", "7700", "--survey", "helicopter"],
    "uav-dense": ["--seed", "7701", "--survey", "uav", "--density", "140"],
    "fixed-wing": ["--seed", "7702", "--survey", "fixed-wing"],
    "sparse-8": ["--seed", "7704", "--density", "8"],
    "randomised": ["--seed", "7703", "--randomise"],
    # the helicopter family's tiles, every point numbered 1 of 1
    "helicopter-single": ["--seed", "7700", "--survey", "helicopter", "--returns", "single"],
    # a scanner looking 20 degrees ahead and back (the top of the --randomise range)
    "oblique-20": ["--seed", "7705", "--survey", "helicopter", "--look-tilt", "20"],
    # every mast a round concrete column (one mast type a tile in the other families)
    "columns": ["--seed", "7706", "--mast-designs", "concrete"],
}
EXTERNAL = ROOT.parent / "shared" / "external" / "als"


def family_folder(name: str) -> Path:
    """The folder of a family's tiles (generated on first use)."""
    if name == "external":
        return EXTERNAL
    folder = DATA / "ood" / name
    if not folder.is_dir():
        cmd = [
            sys.executable,
            "-m",
            "synthetic",
            "als",
            str(folder),
            "--tiles",
            "3",
            "--size",
            "100",
            "--no-progress",
            *FAMILIES[name],
        ]
        subprocess.run(cmd, check=True, cwd=ROOT)
    return folder


def inputs(folder: Path) -> list[Path]:
    return sorted(folder.glob("*_input.laz"))


def settings_for(model: Path, least: float | None = None) -> Settings:
    s = Settings()
    update = {"model": model} | ({} if least is None else {"auto_min_probability": least})
    s.net = s.net.model_copy(update=update)
    return s


def scores(folder: Path, method: str, model: Path, least: float | None = None) -> np.ndarray:
    """Pooled IoU (K,) of one method on a folder's input tiles (``least``: auto's
    ``net.auto_min_probability``, default the setting's)."""
    s = settings_for(model, least)
    return pooled(folder, lambda t: classify_tile(t, s, method)[0])


def cell(iou: np.ndarray) -> str:
    return " / ".join(f"{iou[k]:.3f}" for k in RAILWAY_INDICES)


def main() -> None:
    if sys.argv[1:2] == ["--scans"]:  # the scan section: bench/generalization_scans.py
        from bench.generalization_scans import main as scans

        return scans(sys.argv[2:])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--families", nargs="*", default=[*FAMILIES, "external"])
    ap.add_argument("--extra", nargs="*", type=Path, default=[], help="more folders of tiles")
    ap.add_argument("--no-adapt", action="store_true", help="rules, network and auto only")
    ap.add_argument("--model", type=Path, default=ROOT / "railseg" / "models" / "als.onnx")
    ap.add_argument("--adapt-minutes", type=float, default=3.0)
    ap.add_argument("--no-matrix", action="store_true", help="adapted models on their own only")
    ap.add_argument("--name", default="generalization")
    ap.add_argument(
        "--auto-min-probability", type=float, default=None, help="auto's net.auto_min_probability"
    )
    a = ap.parse_args()
    from railseg.net.adapt import AdaptOptions, adapt

    folders = {f: family_folder(f) for f in a.families} | {p.name: p for p in a.extra}
    rw = list(RAILWAY_INDICES)
    rows: dict[str, dict[str, np.ndarray]] = {}
    matrix: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for fam, folder in folders.items():
            t0 = time.perf_counter()
            got = {
                m: scores(folder, m, a.model, a.auto_min_probability)
                for m in ("classical", "net", "auto")
            }
            rows[fam] = got
            if a.no_adapt:
                print(f"{fam}: " + ", ".join(f"{m} {cell(v)}" for m, v in got.items()), flush=True)
                continue
            out = Path(tmp) / f"{fam}.onnx"
            card = adapt(inputs(folder), out, Settings().classical, AdaptOptions(a.adapt_minutes))
            got["adapted"] = scores(folder, "net", out)
            others = [f for f in folders if f != fam] if not a.no_matrix else []
            matrix[fam] = {fam: float(got["adapted"][rw].mean())}
            for other in others:
                matrix[fam][other] = float(scores(folders[other], "net", out)[rw].mean())
            print(
                f"{fam}: {time.perf_counter() - t0:.0f} s, adapted in {card.minutes} min, "
                + ", ".join(f"{m} {cell(v)}" for m, v in got.items()),
                flush=True,
            )
    names = " / ".join(NAMES[k].removesuffix("_wire") for k in rw)
    least = a.auto_min_probability
    least = Settings().net.auto_min_probability if least is None else least
    used = f"model `{a.model.name}`; auto's net.auto_min_probability {least:g}"
    lines = [
        f"# {a.name}",
        "",
        f"`python -m bench.generalization {' '.join(sys.argv[1:])}`",
        "",
        f"Pooled IoU, {names}; {used}; adaptations of "
        f"{a.adapt_minutes:g} min on each family's own input tiles.",
        "",
        "| family | classical | shipped (net) | auto | adapted | adapted mIoU - classical |",
        "|---|---|---|---|---|---|",
    ]
    if a.no_adapt:
        lines[4] = f"Pooled IoU, {names}; {used}."
        lines[-2:] = ["| folder | classical | shipped (net) | auto |", "|---|---|---|---|"]
    for fam, got in rows.items():
        cells = " | ".join(cell(got[m]) for m in got)
        if a.no_adapt:
            lines.append(f"| {fam} | {cells} |")
            continue
        gain = got["adapted"][rw].mean() - got["classical"][rw].mean()
        lines.append(f"| {fam} | {cells} | {gain:+.3f} |")
    if not a.no_matrix and not a.no_adapt:
        fams = list(matrix)
        lines += [
            "",
            "Railway mIoU of the model adapted on (row) tested on (column):",
            "",
            "| adapted on | " + " | ".join(fams) + " |",
            "|---|" + "---|" * len(fams),
        ]
        for fam in fams:
            lines.append(f"| {fam} | " + " | ".join(f"{matrix[fam][f]:.3f}" for f in fams) + " |")
    write_report(a.name, lines)


if __name__ == "__main__":
    main()
