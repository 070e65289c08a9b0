"""Choose ``scans.min_visible_width_m`` (``railseg/scans/pole_width.py``) on development sets.

For each bound, every scan of each set runs the ``segment-scans --method net`` default
(verifier, the width bound, the portal merge) on the shipped network's cached outputs
(``bench.fit_pole_verify.network_outputs``) and is scored as ``bench.generalization --scans``
scores it: mast point IoU / pole precision / pole recall. The development sets: the
out-of-distribution families of ``bench.generalization --scans`` (seeds 8100-8115) and the
development trips 7720-7729 and 9310-9315r of ``bench.fit_pole_verify``. The rule: the
largest bound that costs no development set more than one pole of recall. The external scans
(``shared/external/scans``) are printed beside them, never used to choose.

    python -m bench.experiments.pole_width
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from bench.fit_pole_verify import network_outputs, trip_dir
from bench.generalization_scans import FAMILIES, SHIPPED, family_trip
from bench.paths import DATA, write_report
from bench.quality.scan_poles import Score
from railseg.scans.labels import encode, net_instances
from railseg.scans.pole_verify import load_verifier

BOUNDS = (0.0, 0.18, 0.2, 0.22, 0.24, 0.26)
DEV_TRIPS = [f"{k}" for k in range(7720, 7730)] + [f"{k}r" for k in range(9310, 9316)]


def score(d: np.lib.npyio.NpzFile, bound: float) -> Score:
    """The default steps with ``bound`` on every cached scan of one set."""
    v, out = load_verifier(), Score()
    for k in range(int(d["n"])):
        xyz, truth = d[f"pts{k}"][:, :3], d[f"truth{k}"]
        probs = d[f"probs{k}"].astype(np.float32)
        idx = probs.argmax(axis=1).astype(np.uint8)
        lab = net_instances(xyz, idx, probs, 0.0, v, True, min_width=bound)
        out.add(xyz, truth, encode(*lab), 0.0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, default=DATA / "pole_verify" / "net_cache_scan")
    a = ap.parse_args()
    sets = {f: family_trip(f, 4.0) for f in FAMILIES}
    sets |= {f"trip {k}": trip_dir(DATA / "pole_verify", k, 3.0) for k in DEV_TRIPS}
    sets["external (not used to choose)"] = family_trip("external", 4.0)
    lines = [
        "# pole_width",
        "",
        "`python -m bench.experiments.pole_width`: mast point IoU / pole precision / pole recall "
        "of `segment-scans --method net` (shipped scan.onnx, its verifier, the portal merge) "
        "with each bound on the visible width (m; 0: off). Lost: poles of recall lost against "
        "no bound.",
        "",
        "| set | " + " | ".join(f"{b:g}" for b in BOUNDS) + " |",
        "|---|" + "---|" * len(BOUNDS),
    ]
    worst = dict.fromkeys(BOUNDS, 0)
    for name, trip in sets.items():
        d = network_outputs(trip, a.cache, SHIPPED)
        got = {b: score(d, b) for b in BOUNDS}
        base = got[0.0].poles.true_pos
        cells = []
        for b, s in got.items():
            lost = base - s.poles.true_pos
            if not name.startswith("external"):
                worst[b] = max(worst[b], lost)
            iou = s.inter / s.union if s.union else float("nan")
            p = s.poles
            cells.append(f"{iou:.3f} / {p.precision:.3f} / {p.recall:.3f} ({lost})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    chosen = max(b for b in BOUNDS if worst[b] <= 1)
    lines += [
        "",
        "Most poles any development set lost: "
        + ", ".join(f"{b:g} m: {worst[b]}" for b in BOUNDS)
        + f". Chosen (the largest bound that costs no development set more than one pole): "
        f"**{chosen:g} m**.",
    ]
    write_report("pole_width", lines)


if __name__ == "__main__":
    main()
