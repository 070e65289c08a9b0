"""The cut-off poles of ``railseg/scans/pole_cut.py``: how near and how sure they must be.

Each setting of (``MIN_MAST_PROB``, ``MAX_RANGE_M``) (``CUT_DEG`` 1 degree; "off": no
instance kept without the verifier, as before) runs the ``segment-scans --method net`` default
steps on the shipped network's cached outputs of every set of ``bench.experiments.pole_width``
(the out-of-distribution families, development trips 7720-7729 and 9310-9315r, the external
scans printed beside them and never used to choose), with the shipped verifier at each of its
thresholds 0.5 and 0.6. Pooled over the development sets: mast point IoU / pole precision /
pole recall, and min(precision, recall), the rule of ``bench.experiments.verify_threshold``.

    python -m bench.experiments.pole_cut
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from unittest import mock

from bench.experiments.pole_width import EXTERNAL, scan_sets, score
from bench.fit_pole_verify import network_outputs
from bench.generalization_scans import SHIPPED
from bench.paths import DATA, write_report
from bench.quality.scan_poles import Score
from railseg.scans import pole_cut
from railseg.scans.pole_verify import load_verifier
from railseg.scans.pole_width import MIN_VISIBLE_WIDTH_M

#: (MIN_MAST_PROB, MAX_RANGE_M); a probability above 1 keeps no cut-off instance ("off")
SETTINGS = ((2.0, 15.0), (0.5, 15.0), (0.8, 15.0), (0.9, 15.0), (0.8, 60.0))
THRESHOLDS = (0.5, 0.6)


def pooled(scores: list[Score]) -> str:
    """IoU / precision / recall (min) of scores summed."""
    inter, union = sum(s.inter for s in scores), sum(s.union for s in scores)
    tp = sum(s.poles.true_pos for s in scores)
    p = tp / max(sum(s.poles.predicted for s in scores), 1)
    r = tp / max(sum(s.poles.truth for s in scores), 1)
    return f"{inter / max(union, 1):.3f} / {p:.3f} / {r:.3f} ({min(p, r):.3f})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, default=DATA / "pole_verify" / "net_cache_scan")
    a = ap.parse_args()
    sets = scan_sets()
    data = {name: network_outputs(trip, a.cache, SHIPPED) for name, trip in sets.items()}
    base = load_verifier()
    rows = []
    for prob, near in SETTINGS:
        name = "off" if prob > 1 else f"mast probability >= {prob:g}, within {near:g} m"
        for t in THRESHOLDS:
            v = replace(base, threshold=t)
            with (
                mock.patch.object(pole_cut, "MIN_MAST_PROB", prob),
                mock.patch.object(pole_cut, "MAX_RANGE_M", near),
            ):
                got = {n: score(d, MIN_VISIBLE_WIDTH_M, v) for n, d in data.items()}
            dev = [s for n, s in got.items() if n != EXTERNAL]
            rows.append(f"| {name} | {t:g} | {pooled(dev)} | {pooled([got[EXTERNAL]])} |")
            print(rows[-1], flush=True)
    write_report(
        "pole_cut",
        [
            "# pole_cut",
            "",
            "`python -m bench.experiments.pole_cut`: `segment-scans --method net` (shipped "
            "scan.onnx and verifier at each threshold, width bounds, portal merge) with the "
            "near instances whose top the field of view cuts off (1 degree) kept on the "
            "network's word. Mast point IoU / pole precision / pole recall (min of the two).",
            "",
            "| cut-off instances kept without the verifier | threshold | pooled development "
            "sets | external (not used to choose) |",
            "|---|---|---|---|",
            *rows,
        ],
    )


if __name__ == "__main__":
    main()
