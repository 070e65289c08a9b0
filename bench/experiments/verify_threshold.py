"""Choose the pole verifier's threshold on sets outside the training ranges (issue 25's rule).

``bench.fit_pole_verify`` fits the verifier on development trips of the training sensor and
chooses its threshold there. This chooses it again on the development sets whose sensors,
mounts, intensity conventions and mast designs lie outside the training ranges: the
out-of-distribution families of ``bench.generalization --scans`` (seeds 8100-8115) and the
development trips 7720-7729 and 9310-9315r, every one through the ``segment-scans --method
net`` default steps (verifier, width estimate, portal merge) on the shipped network's cached
outputs (``bench.fit_pole_verify.network_outputs``). The rule: of 0.2, 0.3, ... 0.6, the
threshold of the largest min(pole precision, pole recall) pooled over those sets. The external
scans (``shared/external/scans``) are printed beside them, never used to choose. ``--write``
sets the chosen threshold in ``railseg/models/pole_verify.json`` (its ``fit`` records how).

    python -m bench.experiments.verify_threshold [--write]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from bench.experiments.pole_width import CACHE, EXTERNAL, scan_sets, score
from bench.fit_pole_verify import network_outputs
from bench.generalization_scans import SHIPPED
from bench.paths import write_report
from railseg.scans.pole_scores import PoleCounts
from railseg.scans.pole_verify import MODEL, Verifier, load_verifier
from railseg.scans.pole_width import MIN_VISIBLE_WIDTH_M

THRESHOLDS = (0.2, 0.3, 0.4, 0.5, 0.6)


def counts(d: np.lib.npyio.NpzFile, v: Verifier) -> PoleCounts:
    """Pole counts of the default steps with verifier ``v`` on every cached scan of a set."""
    return score(d, MIN_VISIBLE_WIDTH_M, v).poles


def pr(c: PoleCounts) -> str:
    return f"{c.precision:.3f} / {c.recall:.3f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, default=CACHE)
    ap.add_argument("--write", action="store_true", help="set it in the shipped verifier JSON")
    a = ap.parse_args()
    sets = scan_sets()
    base = load_verifier()
    got: dict[str, dict[float, PoleCounts]] = {}
    for name, trip in sets.items():
        d = network_outputs(trip, a.cache, SHIPPED)
        got[name] = {t: counts(d, replace(base, threshold=t)) for t in THRESHOLDS}
        print(name, " | ".join(f"{t:g}: {pr(c)}" for t, c in got[name].items()), flush=True)
    pooled = {}
    for t in THRESHOLDS:
        pooled[t] = PoleCounts()
        for name in sets:
            if name != EXTERNAL:
                pooled[t] += got[name][t]
    best = max(THRESHOLDS, key=lambda t: (min(pooled[t].precision, pooled[t].recall), t))
    shipped = json.loads(MODEL.read_text(encoding="utf-8"))
    fitted = shipped["fit"].get("threshold_on_fit_trips", shipped["threshold"])
    lines = [
        "# verify_threshold",
        "",
        "`python -m bench.experiments.verify_threshold`: pole precision / recall of "
        "`segment-scans --method net` (shipped scan.onnx and verifier, width estimate, portal "
        "merge) with each verifier threshold.",
        "",
        "| set | " + " | ".join(f"{t:g}" for t in THRESHOLDS) + " |",
        "|---|" + "---|" * len(THRESHOLDS),
        *(f"| {n} | " + " | ".join(pr(got[n][t]) for t in THRESHOLDS) + " |" for n in sets),
        "| **pooled development sets** | "
        + " | ".join(f"**{pr(pooled[t])}**" for t in THRESHOLDS)
        + " |",
        "",
        f"Chosen (the largest pooled min(precision, recall)): **{best:g}** "
        f"(fitted on the training sensor's trips: {fitted:g}).",
    ]
    write_report("verify_threshold", lines)
    if a.write:
        shipped["fit"]["threshold_on_fit_trips"] = fitted
        shipped["fit"]["threshold_chosen_by"] = (
            "python -m bench.experiments.verify_threshold --write"
        )
        shipped["threshold"] = best
        MODEL.write_text(json.dumps(shipped, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
