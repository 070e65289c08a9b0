"""Pooled IoU of the classical segmenter on a held-out synthetic ALS test set, three rows.

Generates (or reuses, cached under ``bench/data/``) ``--tiles`` tiles from ``--seed`` (never
used for tuning; development used seed 100) and runs

- ``robust``: the robust pipeline on the whole tile;
- ``seed``: seed 000 as published, on the whole tile;
- ``seed-crop``: seed 000 after the paper's hand crop: the truth track axes (json
  ``axes_local``) ± ``classical.seed_method.corridor_crop_m`` (5 m, the paper's 10 m corridor),
  ground (class 2, pre-classified in these tiles) removed. The crop stands in for the person
  who cut the corridor by hand; points outside it are predicted "other".

IoU is always over every point of the tile. With all rows (the default) the markdown goes to
``bench/results/classical.md``; ``--rows`` runs a subset and only prints it.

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
from railseg.classical import classify  # noqa: E402
from railseg.config import Settings  # noqa: E402
from railseg.io.las import read_tile, write_prediction  # noqa: E402
from railseg.metrics import REPORTED, evaluate_pairs, markdown, pair_files  # noqa: E402
from railseg.segment import segment_file  # noqa: E402


def test_set(seed: int, tiles: int, preclassified: bool) -> Path:
    from synthetic.als import generate_tiles

    out = _HERE / "data" / f"heldout_{seed}"
    if len(list(out.glob("tile_*_input.laz"))) < tiles:
        generate_tiles(out, tiles=tiles, seed=seed, ground_preclassified=preclassified)
    return out


ROWS = {
    "robust": "robust",
    "seed": "seed as published, whole tile",
    "seed-crop": "seed, paper's hand-cropped corridor (truth axes ± 5 m, ground removed)",
}


def truth_corridor(js: Path, origin: np.ndarray) -> list[np.ndarray]:
    """The truth track axes of a tile in the reader's local frame (the 'hand' of the crop)."""
    meta = json.loads(js.read_text())
    shift = np.asarray(meta["origin"], np.float64) - origin
    return [np.asarray(a, np.float64) + shift for a in meta["axes_local"]]


def segment_cropped(src: Path, dst: Path, settings: Settings) -> None:
    """The seed variant on the tile's truth corridor (what a person cropping by hand would do)."""
    tile = read_tile(src, settings.io.chunk_size)
    corridor = truth_corridor(src.with_name(src.name.replace("_input.laz", ".json")), tile.origin)
    indices, probs = classify(tile.local_xyz(), tile.classification, settings.classical, corridor)
    write_prediction(src, dst, indices, probs if settings.io.write_probabilities else None)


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


def run_row(row: str, data: Path, seed: int) -> tuple:
    """Segment every tile for one row; (evaluation, seconds)."""
    out = _HERE / "data" / f"pred_{seed}_{row}"
    settings = Settings()
    settings.classical.variant = "robust" if row == "robust" else "seed"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    for src in track(sorted(data.glob("tile_*_input.laz")), description=row):
        if row == "seed-crop":
            segment_cropped(src, out / src.name, settings)
        else:
            segment_file(src, out / src.name, settings)
    dt = time.perf_counter() - t0
    truth = sorted(p for p in data.glob("tile_*.laz") if not p.stem.endswith("_input"))
    return evaluate_pairs([p for p in pair_files(out, data) if p[1] in truth]), dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--tiles", type=int, default=10)
    ap.add_argument("--plain-ground", action="store_true", help="input without ground class 2")
    ap.add_argument("--rows", default=",".join(ROWS), help="comma-separated subset of rows")
    args = ap.parse_args()
    rows = args.rows.split(",")
    if unknown := set(rows) - set(ROWS):
        ap.error(f"unknown rows {sorted(unknown)}; choose from {list(ROWS)}")
    data = test_set(args.seed, args.tiles, not args.plain_ground)
    parts = [f"# Classical segmentation, held-out seed {args.seed}\n", describe(data), ""]
    summary = []
    for row in rows:
        ev, dt = run_row(row, data, args.seed)
        parts += [markdown(ev, f"## {ROWS[row]} (segmentation {dt:.0f} s)"), spread(ev), ""]
        summary.append(f"| {row} | " + " | ".join(f"{ev.pooled[k]:.3f}" for k in REPORTED) + " |")
    head = "| variant | " + " | ".join(classes.NAMES[k] for k in REPORTED) + " |"
    table = "\n".join([head, "|" + "---|" * (len(REPORTED) + 1), *summary])
    parts.insert(2, f"\n## Pooled IoU\n\n{table}\n\n{NOTES}\n")
    text = "\n".join(parts)
    if rows == list(ROWS):
        res = _HERE / "results"
        res.mkdir(exist_ok=True)
        (res / "classical.md").write_text(text)
    print(text)


NOTES = (
    "IoU over every point of every tile. seed-crop: seed 000 on the truth track axes ± 5 m "
    "(the paper's hand-cut 10 m corridor) with ground (class 2: terrain, ballast, sleepers) "
    "removed, points outside the crop predicted other. Seed 000 published rail 0.45-0.52 and "
    "contact 0.63-0.81 on two hand-cut straight Dutch corridors, and no catenary rule."
)


if __name__ == "__main__":
    main()
