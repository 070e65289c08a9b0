"""Pooled IoU of the classical segmenter on a held-out synthetic ALS test set, three rows.

Generates (or reuses, cached under ``bench/data/``) ``--tiles`` tiles from ``--seed`` (never
used for tuning; development used seed 100) and runs

- ``robust``: the robust pipeline on the whole tile;
- ``seed``: seed 000 as published, on the whole tile;
- ``seed-crop``: seed 000 after the paper's hand crop: the truth track axes (json
  ``axes_local``) ± ``classical.seed_method.corridor_crop_m`` (5 m, the paper's 10 m corridor),
  ground (class 2, pre-classified in these tiles) removed. The crop stands in for the person
  who cut the corridor by hand; points outside it are predicted "other".

Paper conditions (``--paper-conditions``, on by default): ``--tiles`` tiles from seed + 1,
straight and flat (``corridor_overrides`` curve_prob 0, max_grade 0), 1 track on even and 2
on odd indices, cached under ``bench/data/paper_<seed+1>``, with four rows: ``paper-robust``,
``paper-seed``, ``paper-seed-crop`` (as above) and ``paper-seed-crop-ground``: the hand crop
with ground kept (``seed_method.remove_ground = False``; the paper's track bed survived its
ground filter, its figures show the bed among the unclassified points).

Gauge (``--gauge G``): the test set is drawn with track gauge G (``scene_overrides``), cached
under ``bench/data/heldout_<seed>_gauge<G>``, and processed with ``classical.rails.gauge = G``;
its section (``# Gauge G m ...``) replaces the one of the same title in the results file and
the other rows and sections are not run.

IoU is always over every point of the tile. With all rows (the default) the markdown goes to
``bench/results/classical.md``; ``--rows`` runs a subset and only prints it (``--rows none``
skips the main rows). The paper section, when run, replaces (or is appended as) the last
section of that file, the rest of which (gauge sections included) is kept. ``--data`` moves the
cache of tiles and predictions (default ``bench/data``).

    python -m bench.quality.classical --seed 2026 --tiles 10
    python -m bench.quality.classical --seed 2026 --tiles 10 --rows none  # paper section only
    python -m bench.quality.classical --seed 2030 --tiles 5 --rows robust --gauge 1.524
"""

from __future__ import annotations

import argparse
import json
import re
import time
from pathlib import Path

import numpy as np
from rich.progress import track

from bench import paths
from bench.quality.classical_report import NOTES, PAPER_NOTES, describe, spread
from railseg import classes
from railseg.classical import classify
from railseg.config import Settings
from railseg.evaluate import REPORTED, evaluate_pairs, pair_files
from railseg.evaluate import to_markdown as markdown
from railseg.io.las import read_tile, write_prediction
from railseg.segment_tile import segment_file

DATA = paths.DATA


def _generate_tiles():
    """``generate_tiles`` from wherever the synthetic package keeps it."""
    try:
        from synthetic.tiles import generate_tiles
    except ImportError:
        from synthetic.als import generate_tiles
    return generate_tiles


def test_set(
    seed: int, tiles: int, preclassified: bool, gauge: float | None = None, **survey
) -> Path:
    """Held-out tiles of ``seed``; ``survey``: ``density``, ``survey``, ``ideal`` of the ALS."""
    out = DATA / (f"heldout_{seed}" if gauge is None else f"heldout_{seed}_gauge{gauge:.3f}")
    if survey:
        out = out.with_name(out.name + "_" + _survey_tag(**survey))
    scene = None if gauge is None else {"gauge": gauge}
    if len(list(out.glob("tile_*_input.laz"))) < tiles:
        _generate_tiles()(
            out,
            tiles=tiles,
            seed=seed,
            ground_preclassified=preclassified,
            scene_overrides=scene,
            **{k: v for k, v in survey.items() if v is not None},
        )
    return out


def _survey_tag(density=None, survey=None, ideal=False) -> str:
    return f"{survey or 'default'}_d{density or 'drawn'}_{'ideal' if ideal else 'errors'}"


PAPER_CORRIDOR = {"curve_prob": 0.0, "max_grade": 0.0}  # straight and flat
PAPER_HEAD = "# Paper conditions"


def paper_set(seed: int, tiles: int, preclassified: bool) -> Path:
    """Straight, flat tiles of 1-2 tracks from ``seed`` (the paper's setting)."""
    out = DATA / f"paper_{seed}"
    for i in range(tiles):
        if not (out / f"tile_{i:03d}.json").exists():
            _generate_tiles()(
                out,
                tiles=1,
                seed=seed,
                start=i,
                n_tracks=1 + i % 2,
                ground_preclassified=preclassified,
                corridor_overrides=PAPER_CORRIDOR,
                progress=False,
            )
    return out


ROWS = {
    "robust": "robust",
    "seed": "seed as published, whole tile",
    "seed-crop": "seed, paper's hand-cropped corridor (truth axes ± 5 m, ground removed)",
}
PAPER_ROWS = {
    "paper-robust": "paper conditions: robust",
    "paper-seed": "paper conditions: seed as published, whole tile",
    "paper-seed-crop": "paper conditions: seed, hand crop (truth axes ± 5 m), ground removed",
    "paper-seed-crop-ground": "paper conditions: seed, hand crop (truth axes ± 5 m), ground kept",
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


def run_row(row: str, data: Path, seed: int, gauge: float | None = None, tag: str = "") -> tuple:
    """Segment every tile for one row; (evaluation, seconds)."""
    out = DATA / (f"pred_{seed}_{row}" if gauge is None else f"pred_{seed}_{row}_g{gauge:.3f}")
    out = out.with_name(out.name + tag)
    base = row.removeprefix("paper-")
    settings = Settings()
    if gauge is not None:
        settings.classical.rails.gauge = gauge
    settings.classical.variant = "robust" if base == "robust" else "seed"
    settings.classical.seed_method.remove_ground = base != "seed-crop-ground"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    for src in track(sorted(data.glob("tile_*_input.laz")), description=row):
        if base.startswith("seed-crop"):
            segment_cropped(src, out / src.name, settings)
        else:
            segment_file(src, out / src.name, settings)
    dt = time.perf_counter() - t0
    truth = sorted(p for p in data.glob("tile_*.laz") if not p.stem.endswith("_input"))
    return evaluate_pairs([p for p in pair_files(out, data) if p[1] in truth]), dt


def section(
    title: str, data: Path, rows: dict, tag: int, notes: str, gauge: float | None = None
) -> str:
    """Markdown of one row set: tile list, pooled table, notes, per-tile tables."""
    parts = [f"{title}\n", describe(data), ""]
    summary = []
    for row, name in rows.items():
        ev, dt = run_row(row, data, tag, gauge)
        parts += [markdown(ev, f"## {name} (segmentation {dt:.0f} s)"), spread(ev), ""]
        summary.append(f"| {row} | " + " | ".join(f"{ev.pooled[k]:.3f}" for k in REPORTED) + " |")
    head = "| variant | " + " | ".join(classes.NAMES[k] for k in REPORTED) + " |"
    table = "\n".join([head, "|" + "---|" * (len(REPORTED) + 1), *summary])
    parts.insert(2, f"\n## Pooled IoU\n\n{table}\n\n{notes}\n")
    return "\n".join(parts)


def main() -> None:
    global DATA
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--tiles", type=int, default=10)
    ap.add_argument("--plain-ground", action="store_true", help="input without ground class 2")
    ap.add_argument(
        "--rows", default=",".join(ROWS), help="comma-separated subset of rows, or none"
    )
    ap.add_argument("--gauge", type=float, help="track gauge (m) of the test set and the setting")
    ap.add_argument("--data", type=Path, default=DATA, help="cache of tiles and predictions")
    ap.add_argument(
        "--survey",
        choices=["helicopter", "uav", "fixed-wing"],
        help="ALS survey preset of the test sets (default: the generator's)",
    )
    ap.add_argument("--density", type=float, help="ALS density (pts/m²) of the test sets")
    ap.add_argument("--ideal", action="store_true", help="test sets without the ALS error model")
    ap.add_argument(
        "--densities",
        help="realism section instead: robust rows at these densities "
        "(e.g. 10,30,100), ideal and with the error model",
    )
    ap.add_argument(
        "--paper-conditions",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="also the straight, flat, 1-2 track section from seed + 1",
    )
    args = ap.parse_args()
    DATA = args.data
    survey = {"survey": args.survey, "density": args.density, "ideal": args.ideal}
    survey = {k: v for k, v in survey.items() if v}
    rows = [] if args.rows == "none" else args.rows.split(",")
    if unknown := set(rows) - set(ROWS):
        ap.error(f"unknown rows {sorted(unknown)}; choose from {list(ROWS)}")
    res = paths.RESULTS / "classical.md"
    old = res.read_text() if res.exists() else ""
    if args.densities:
        dens = [float(v) for v in args.densities.split(",")]
        title, text = realism(args.seed, args.tiles, not args.plain_ground, dens, args.survey)
        print(text)
        res.write_text(with_section(old, title, text))
        return
    if args.gauge is not None:
        data = test_set(args.seed, args.tiles, not args.plain_ground, args.gauge)
        title = f"{GAUGE_HEAD} {args.gauge:.3f} m, held-out seed {args.seed}, {args.tiles} tiles"
        note = f"Tiles drawn at gauge {args.gauge:.3f} m, `classical.rails.gauge` set to match."
        text = section(title, data, {r: ROWS[r] for r in rows}, args.seed, note, args.gauge)
        print(text)
        res.write_text(with_section(old, title, text))
        return
    main_text, _, paper_text = old.partition(f"\n{PAPER_HEAD}")
    paper_text = f"\n{PAPER_HEAD}{paper_text}" if paper_text else ""
    if rows:
        data = test_set(args.seed, args.tiles, not args.plain_ground, **survey)
        title = f"# Classical segmentation, held-out seed {args.seed}"
        text = section(title, data, {r: ROWS[r] for r in rows}, args.seed, NOTES)
        print(text)
        if rows == list(ROWS) and not survey:
            main_text = text
    if args.paper_conditions:
        ps = args.seed + 1
        data = paper_set(ps, args.tiles, not args.plain_ground)
        title = f"{PAPER_HEAD}: straight, flat, 1-2 tracks, held-out seed {ps}"
        text = section(title, data, PAPER_ROWS, ps, PAPER_NOTES)
        print(text)
        paper_text = "\n" + text
    new = (main_text.rstrip("\n") + "\n" if main_text else "") + paper_text
    for chunk in _chunks(old):  # the gauge sections stay
        if chunk.startswith(GAUGE_HEAD) and chunk not in new:
            new = with_section(new, chunk.splitlines()[0], chunk)
    if new != old:
        res.parent.mkdir(exist_ok=True)
        res.write_text(new)


GAUGE_HEAD = "# Gauge"
REALISM_HEAD = "# ALS error model"


def realism(seed: int, tiles: int, preclassified: bool, densities: list[float], survey) -> tuple:
    """Robust pooled IoU per density, ideal tiles beside tiles with the ALS error model."""
    head = "| density (pts/m²) | ALS | " + " | ".join(classes.NAMES[k] for k in REPORTED)
    lines = [head + " | points |", "|" + "---|" * (len(REPORTED) + 3)]
    for dens in densities:
        for ideal in (True, False):
            opts = {"density": dens, "survey": survey, "ideal": ideal}
            data = test_set(seed, tiles, preclassified, **opts)
            ev, _ = run_row("robust", data, seed, tag="_" + _survey_tag(**opts))
            n = sum(json.loads(j.read_text())["n_points"] for j in data.glob("tile_*.json"))
            cells = " | ".join(f"{ev.pooled[k]:.3f}" for k in REPORTED)
            lines.append(
                f"| {dens:g} | {'ideal' if ideal else 'errors'} | {cells} | {n / 1e6:.1f} M |"
            )
    title = f"{REALISM_HEAD}: held-out seed {seed}, {tiles} tiles, survey {survey or 'default'}"
    note = (
        "Robust variant, pooled IoU over every point (truth 0 ignored). `ideal`: the same "
        "tiles without the error model (`--ideal`)."
    )
    return title, f"{title}\n\n" + "\n".join(lines) + f"\n\n{note}\n"


def _chunks(text: str) -> list[str]:
    """``text`` cut before each top-level ``# `` heading."""
    return [c for c in re.split(r"(?m)^(?=# )", text) if c]


def with_section(old: str, title: str, text: str) -> str:
    """``old`` with the section headed ``title`` replaced by ``text`` (else put before the
    paper section, or at the end)."""
    chunks = [c for c in _chunks(old) if not c.startswith(title)]
    at = next((i for i, c in enumerate(chunks) if c.startswith(PAPER_HEAD)), len(chunks))
    chunks.insert(at, text.rstrip("\n") + "\n\n")
    return "".join(c if c.endswith("\n") else c + "\n" for c in chunks).rstrip("\n") + "\n"


if __name__ == "__main__":
    main()
