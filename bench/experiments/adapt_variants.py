"""``railseg adapt`` settings compared on development families (never the external sample).

    python -m bench.experiments.adapt_variants --families sparse-8 randomised --minutes 3

Each variant adapts the shipped model on a family's own input tiles for ``--minutes`` and is
scored by the family's truth (pooled IoU rail / contact / catenary / mast, railway mIoU),
beside the classical rules, the shipped model zero-shot and ``--method auto``. Written to
``bench/results/adapt_variants.md`` (``--name``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from bench.generalization import cell, family_folder, inputs, scores
from bench.paths import ROOT, write_report
from railseg.classes import RAILWAY_INDICES
from railseg.config import Settings
from railseg.net.adapt import AdaptOptions, adapt

VARIANTS = {
    "default (3 rounds, anchor 0.25)": {},
    "1 round (no relabelling)": {"rounds": 1},
    "3 rounds, no anchor": {"anchor_share": 0.0},
    "3 rounds, anchor 0.5": {"anchor_share": 0.5},
    "first labels from auto (the base model checked by the rules)": {"teacher": "auto"},
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--families", nargs="+", default=["sparse-8", "randomised"])
    ap.add_argument("--minutes", type=float, default=3.0)
    ap.add_argument("--variants", nargs="*", default=list(VARIANTS))
    ap.add_argument("--name", default="adapt_variants", help="bench/results/NAME.md")
    a = ap.parse_args()
    model = ROOT / "railseg" / "models" / "als.onnx"
    rw = list(RAILWAY_INDICES)
    lines = [
        f"# {a.name}",
        "",
        f"`python -m bench.experiments.adapt_variants {' '.join(sys.argv[1:])}`",
        "",
        "| family | variant | rail / contact / catenary / mast | railway mIoU |",
        "|---|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for fam in a.families:
            folder = family_folder(fam)
            rows = {"classical": "classical rules", "net": "shipped, zero-shot"}
            for method, what in (rows | {"auto": "shipped, --method auto"}).items():
                got = scores(folder, method, model)
                lines.append(f"| {fam} | {what} | {cell(got)} | {got[rw].mean():.3f} |")
            for name in a.variants:
                opts = replace(AdaptOptions(a.minutes), **VARIANTS[name])
                out = Path(tmp) / "m.onnx"
                card = adapt(inputs(folder), out, Settings().classical, opts)
                got = scores(folder, "net", out)
                lines.append(
                    f"| {fam} | {name}, steps {card.steps} | {cell(got)} | {got[rw].mean():.3f} |"
                )
                print(lines[-1], flush=True)
    write_report(a.name, lines)


if __name__ == "__main__":
    main()
