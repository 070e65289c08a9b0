"""Text of ``bench.quality.classical``'s report: tile descriptions, spreads and notes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from railseg.evaluate import REPORTED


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


NOTES = (
    "IoU over every point of every tile. seed-crop: seed 000 on the truth track axes ± 5 m "
    "(the paper's hand-cut 10 m corridor) with ground (class 2: terrain, ballast, sleepers) "
    "removed, points outside the crop predicted other. Seed 000 published rail 0.45-0.52 and "
    "contact 0.63-0.81 on two hand-cut straight Dutch corridors, and no catenary rule."
)

PAPER_NOTES = (
    "The paper's setting: straight (no curves) and flat (grade 0) corridors, 1 track on even and "
    "2 on odd tile indices, everything else (scene, ALS) drawn as in the main set. IoU over every "
    "point of every tile. seed-crop: hand crop (truth axes ± 5 m), ground (class 2: terrain, "
    "ballast, sleepers) removed; seed-crop-ground: the same crop with ground kept "
    "(`seed_method.remove_ground = False`), as the paper's track bed survived its ground filter "
    "(its figures show the bed among the unclassified points). Published: rail 0.45-0.52, "
    "contact 0.63-0.81, no catenary or mast rule."
)
