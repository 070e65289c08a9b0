"""Pooled IoU of the classical segmenter, both variants, on a held-out synthetic ALS test set.

Generates (or reuses, cached under ``bench/data/``) ``--tiles`` tiles from ``--seed`` (never
used for tuning; development used seed 100), runs ``--variant robust`` and ``--variant seed``
and writes the markdown table to ``bench/results/classical.md``.

    python bench/eval_classical.py --seed 2026 --tiles 10
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))

import numpy as np  # noqa: E402
from rich.progress import track  # noqa: E402

from railseg import classes  # noqa: E402
from railseg.config import Settings  # noqa: E402
from railseg.metrics import REPORTED, evaluate_pairs, markdown, pair_files  # noqa: E402
from railseg.segment import segment_file  # noqa: E402


def test_set(seed: int, tiles: int, preclassified: bool) -> Path:
    from synthetic.als import generate_tiles

    out = _HERE / "data" / f"heldout_{seed}"
    if len(list(out.glob("tile_*_input.laz"))) < tiles:
        generate_tiles(out, tiles=tiles, seed=seed, ground_preclassified=preclassified)
    return out


def describe(data: Path) -> str:
    rows = []
    for js in sorted(data.glob("tile_*.json")):
        m = json.loads(js.read_text())
        c = m["corridor"]
        curved = any(e.get("type", "") != "straight" for e in c["elements"])
        rows.append(
            f"{js.stem}: {c['n_tracks']} track(s), {m['n_points'] / 1e6:.2f} M pts, "
            f"max grade {100 * c['max_abs_grade']:.1f} %, {'curved' if curved else 'straight'}"
        )
    return "\n".join(f"- {r}" for r in rows)


def spread(ev) -> str:
    cells = []
    for k in REPORTED:
        v = np.array([iou[k] for _, iou in ev.tiles], float)
        v = v[~np.isnan(v)]
        cells.append(f"{v.min():.3f}-{v.max():.3f}" if len(v) else "-")
    return "| per-tile min-max | " + " | ".join(cells) + " |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--tiles", type=int, default=10)
    ap.add_argument("--plain-ground", action="store_true", help="input without ground class 2")
    args = ap.parse_args()
    data = test_set(args.seed, args.tiles, not args.plain_ground)
    truth = sorted(p for p in data.glob("tile_*.laz") if not p.stem.endswith("_input"))
    parts = [f"# Classical segmentation, held-out seed {args.seed}\n", describe(data), ""]
    summary = []
    for variant in ("robust", "seed"):
        out = _HERE / "data" / f"pred_{args.seed}_{variant}"
        settings = Settings()
        settings.classical.variant = variant
        out.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        for src in track(sorted(data.glob("tile_*_input.laz")), description=variant):
            segment_file(src, out / src.name, settings)
        dt = time.perf_counter() - t0
        ev = evaluate_pairs([p for p in pair_files(out, data) if p[1] in truth])
        parts += [markdown(ev, f"## {variant} (segmentation {dt:.0f} s)"), spread(ev), ""]
        summary.append(
            f"| {variant} | " + " | ".join(f"{ev.pooled[k]:.3f}" for k in REPORTED) + " |"
        )
    head = "| variant | " + " | ".join(classes.NAMES[k] for k in REPORTED) + " |"
    table = "\n".join([head, "|" + "---|" * (len(REPORTED) + 1), *summary])
    parts.insert(2, f"\n## Pooled IoU\n\n{table}\n")
    text = "\n".join(parts)
    res = _HERE / "results"
    res.mkdir(exist_ok=True)
    (res / "classical.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
