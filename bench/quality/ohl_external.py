"""``railseg ohl`` on the external ALS sample (another generator's tiles; measured, never fitted).

    python -m bench.quality.ohl_external [--external DIR] [--work DIR] [--name ohl_external]

No truth geometry comes with the sample, so two runs are compared: ``railseg ohl`` on its
truth tiles (``tileNN.laz``, exact classes) and on ``railseg segment --method auto`` of its
``tileNN_input.laz`` (``infer.py``'s default, what a user runs). Masts are scored against the
truth's mast points (each group of mast points within 1 m of each other, its median in plan);
the contact wire heights and staggers of the second run against the first, metre by metre
(the nearest metre of the first within 0.3 m); the exceedances of each are listed.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import laspy
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from bench.generalization import EXTERNAL
from bench.paths import DATA, write_report
from bench.quality.ohl_score import MAST_M
from railseg.classes import CLASSES, MAST
from railseg.ohl.config import OhlConfig
from railseg.ohl.load import read_survey
from railseg.ohl.measure import OhlResult, measure


def true_masts(external: Path) -> np.ndarray:
    """(K, 2) CRS positions of the truth's masts: the median of each group of mast points."""
    out = []
    for tile in sorted(external.glob("tile??.laz")):
        las = laspy.read(tile)
        xyz = np.column_stack([las.x, las.y])[
            np.asarray(las.classification) == CLASSES[MAST].las_code
        ]
        pairs = cKDTree(xyz).query_pairs(1.0, output_type="ndarray")
        graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), (len(xyz),) * 2)
        _, group = connected_components(graph, directed=False)
        out += [np.median(xyz[group == g], axis=0) for g in np.unique(group)]
    return np.array(out).reshape(-1, 2)


def _auto(external: Path, work: Path) -> Path:
    """``segment --method auto`` of the sample's input tiles (made once, from links to them)."""
    inputs, auto = work / "inputs", work / "auto"
    inputs.mkdir(parents=True, exist_ok=True)
    for t in sorted(external.glob("tile??_input.laz")):
        if not (inputs / t.name).exists():
            (inputs / t.name).symlink_to(t.resolve())
    if not auto.is_dir():
        cmd = ["railseg", "segment", str(inputs), f"{auto}/", "--method", "auto", "--no-progress"]
        subprocess.run(cmd, check=True)
    return auto


def _metres(r: OhlResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CRS xy, height and stagger of every measured metre of contact wire."""
    xy = np.concatenate([f.a[:, :2] for f in r.frames]) + r.survey.origin[:2]
    h = np.concatenate([w.height for w in r.contact])
    st = np.concatenate([w.stagger for w in r.contact])
    ok = np.isfinite(h)
    return xy[ok], h[ok], st[ok]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--external", type=Path, default=EXTERNAL)
    ap.add_argument("--work", type=Path, default=DATA / "ohl_external")
    ap.add_argument("--name", default="ohl_external")
    a = ap.parse_args(argv)
    # the sample's _input tiles hold no railway class: ohl sets them aside
    folders = {"truth": a.external, "auto": _auto(a.external, a.work)}
    runs = {k: measure(read_survey(p), OhlConfig()) for k, p in folders.items()}
    masts = true_masts(a.external)
    rows = []
    for name, r in runs.items():
        est = np.array([m.xyz[:2] for m in r.masts]).reshape(-1, 2) + r.survey.origin[:2]
        d = cKDTree(est).query(masts)[0] if len(est) else np.full(len(masts), np.inf)
        far = cKDTree(masts).query(est)[0] > 1.0 if len(est) else np.zeros(0, bool)
        kinds = sorted({e.kind for e in r.exceedances})
        cells = [name, f"{len(masts)}", f"{len(est)}", f"{np.mean(d <= MAST_M):.3f}"]
        cells += [f"{int(far.sum())}", f"{len(r.exceedances)} ({', '.join(kinds) or '-'})"]
        rows.append("| " + " | ".join(cells) + " |")
    (xt, ht, st), (xa, ha, sa) = _metres(runs["truth"]), _metres(runs["auto"])
    d, j = cKDTree(xt).query(xa)
    ok = d <= 0.3
    dh, ds = ha[ok] - ht[j[ok]], np.abs(sa[ok]) - np.abs(st[j[ok]])
    rms = lambda v: float(np.sqrt(np.mean(v**2))) if len(v) else float("nan")  # noqa: E731
    lines = [
        "# `railseg ohl` on the external ALS sample (measured, never fitted)",
        "",
        f"`python -m bench.quality.ohl_external {' '.join(argv or sys.argv[1:])}`",
        "",
        "Runs on the truth tiles (`truth`) and on `railseg segment --method auto` of the input "
        "tiles (`auto`). Masts against the truth's mast points (within 0.3 m; spurious: none of "
        "them within 1 m).",
        "",
        "| labels | true masts | masts found | within 0.3 m | spurious | exceedances |",
        "|---|---|---|---|---|---|",
        *rows,
        "",
        f"`auto` against `truth`, {int(ok.sum())} metres of contact wire in both: height "
        f"{100 * rms(dh):.1f} cm RMS (99th percentile {100 * np.percentile(np.abs(dh), 99):.1f} "
        f"cm), stagger {100 * rms(ds):.1f} cm RMS.",
    ]
    write_report(a.name, lines)


if __name__ == "__main__":
    main()
