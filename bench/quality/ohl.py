"""Overhead-line report benchmark: ``railseg ohl`` on synthetic worlds against their truth.

    python -m bench.quality.ohl --work bench/data/ohl --seeds 9101 9102 --densities 10 30 100 \
        [--duration 15] [--labels truth rules auto] [--clean] [--name ohl]

Each world is ``python -m synthetic world`` with every fault injected (``--faults all``; with
``--clean`` also a fault-free twin), ALS error model on. ``truth`` reads the world's truth
tiles (exact classes: the geometry alone is measured); ``rules`` first classifies the
world's input tiles with ``railseg segment --method classical``, ``auto`` with ``--method
auto`` (the network checked by the rules: ``infer.py``'s default, what a user runs). Scores:
:mod:`bench.quality.ohl_score`. Targets (issue 27): contact wire height <= 3 cm RMS, stagger
<= 5 cm, mast lean <= 0.5 deg, mast position <= 0.15 m; >= 0.97 of the masts within 0.3 m,
<= 2 % spurious; every fault found, no false exceedance.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from bench.paths import DATA, write_report
from bench.quality.ohl_score import score
from railseg.ohl.config import OhlConfig
from railseg.ohl.load import read_survey
from railseg.ohl.measure import measure


def make_world(work: Path, seed: int, density: float, duration: float, faults: str) -> Path | None:
    """The world (made if missing), or None where the seed's drive has no room for the faults
    (``python -m synthetic world`` says so and exits 2)."""
    out = work / (f"w{seed}_d{density:g}" + ("" if faults == "all" else "_clean"))
    if not (out / "world.json").is_file():
        cmd = [sys.executable, "-m", "synthetic", "world", str(out), "--seed", str(seed)]
        cmd += ["--density", f"{density:g}", "--duration", f"{duration:g}", "--faults", faults]
        if subprocess.run([*cmd, "--no-progress", "--overwrite"]).returncode == 2:
            return None
    return out


def labelled(world: Path, labels: str) -> Path:
    """The folder of classified tiles to report on."""
    if labels == "truth":
        return world / "als"  # the _input tiles hold no railway class: ohl sets them aside
    out = world / f"seg_{labels}"
    if not out.is_dir():
        inputs = world / "inputs"
        inputs.mkdir(exist_ok=True)
        for t in sorted((world / "als").glob("tile_*_input.laz")):
            link = inputs / t.name
            if not link.exists():
                link.symlink_to(t.resolve())
        method = {"rules": "classical", "auto": "auto"}[labels]
        cmd = ["railseg", "segment", str(inputs), f"{out}/", "--method", method]
        subprocess.run([*cmd, "--no-progress"], check=True)
    return out


def _row(name: str, s: dict) -> str:
    found = s.get("faults", {})
    faults = f"{sum(found.values())}/{len(found)}" if found else "-"
    false = s.get("false_exceedances", [])
    kinds = ", ".join(sorted(set(false)))
    cells = [
        name,
        f"{s.get('metres', 0)}",
        f"{100 * s.get('height_rms_m', float('nan')):.1f}",
        f"{100 * s.get('height_bias_m', float('nan')):+.1f}",
        f"{100 * s.get('stagger_rms_m', float('nan')):.1f}",
        f"{s.get('true_masts', 0)}",
        f"{s.get('recall_0.3m', float('nan')):.3f}",
        f"{s.get('spurious', float('nan')):.3f}",
        f"{s.get('position_rms_m', float('nan')):.3f}",
        f"{s.get('lean_rms_deg', float('nan')):.2f}",
        faults,
        f"{len(false)}" + (f" ({kinds})" if kinds else ""),
        f"{len(s.get('truth_exceedances', []))}",
    ]
    return "| " + " | ".join(cells) + " |"


HEADER = [
    "| world, labels | metres | height RMS (cm) | height bias (cm) | stagger RMS (cm) | masts "
    "| within 0.3 m | spurious | position RMS (m) | lean RMS (deg) | faults found "
    "| false exceedances | the truth's own |",
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, default=DATA / "ohl")
    ap.add_argument("--seeds", type=int, nargs="+", default=[9101])
    ap.add_argument("--densities", type=float, nargs="+", default=[10.0, 30.0, 100.0])
    ap.add_argument("--duration", type=float, default=15.0)
    ap.add_argument(
        "--labels", nargs="+", default=["truth", "rules"], choices=["truth", "rules", "auto"]
    )
    ap.add_argument("--clean", action="store_true", help="also fault-free twins")
    ap.add_argument("--name", default="ohl")
    a = ap.parse_args(argv)
    a.work.mkdir(parents=True, exist_ok=True)
    rows, skipped = [], []
    for seed in a.seeds:
        for d in a.densities:
            for faults in ("all", "none") if a.clean else ("all",):
                world = make_world(a.work, seed, d, a.duration, faults)
                if world is None:
                    skipped.append(f"seed {seed} at {d:g} pts/m² (no room for the faults)")
                    continue
                for labels in a.labels:
                    r = measure(read_survey(labelled(world, labels)), OhlConfig())
                    s = score(r, world)
                    rows.append(_row(f"{world.name}, {labels}", s))
                    print(rows[-1], flush=True)
    lines = [
        "# Overhead-line report on synthetic worlds (ALS error model on)",
        "",
        f"`python -m bench.quality.ohl {' '.join(argv or sys.argv[1:])}`",
        "",
        "Worlds of `python -m synthetic world` with every fault (`--faults all`; `_clean`: "
        "none); labels `truth`: the truth tiles, `rules`: `railseg segment --method classical` "
        "on the input tiles, `auto`: the same with `--method auto`. Heights and staggers every "
        "metre where the contact wire was found; masts within 1 m of a true one for position "
        "and lean. The truth's own: stagger exceedances where the world's drawn line breaks "
        "the limit too (not injected, not false).",
        "",
        *HEADER,
        *rows,
        *([""] + [f"Skipped: {', '.join(skipped)}."] if skipped else []),
    ]
    write_report(a.name, lines)


if __name__ == "__main__":
    main()
