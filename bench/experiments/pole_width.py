"""Choose ``scans.min_visible_width_m`` (``railseg/scans/pole_width.py``) on development sets.

For each bound, every scan of each set runs the ``segment-scans --method net`` default
(verifier, the width bound, the portal merge) on the shipped network's cached outputs
(``bench.fit_pole_verify.network_outputs``) and is scored as ``bench.generalization --scans``
scores it: mast point IoU / pole precision / pole recall. The development sets: the
out-of-distribution families of ``bench.generalization --scans`` (seeds 8100-8115) and the
development trips 7720-7729 and 9310-9315r of ``bench.fit_pole_verify``. The rule: the
largest bound that costs no development set more than one pole of recall. The external scans
(``shared/external/scans``) are printed beside them, never used to choose.

``--teacher`` instead counts the candidates of ``railseg adapt-scans``'s teacher
(``railseg/scans/adapt_teacher.py``: the classical detector's and the network's instances,
every second scan, within 60 m) that the bound makes implausible, by truth: masts (at least
half of the points on one) and others.

    python -m bench.experiments.pole_width
    python -m bench.experiments.pole_width --teacher
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from bench.fit_pole_verify import network_outputs, trip_dir
from bench.generalization_scans import FAMILIES, SHIPPED, family_trip
from bench.paths import DATA, write_report
from bench.quality.scan_poles import Score
from railseg.classical.poles import detect_poles
from railseg.scans.adapt_teacher import TeacherConfig, candidates
from railseg.scans.labels import encode, net_instances
from railseg.scans.pole_verify import Verifier, load_verifier
from railseg.scans.pole_width import WidthBounds

BOUNDS = (0.0, 0.18, 0.2, 0.22, 0.24, 0.26)
DEV_TRIPS = [f"{k}" for k in range(7720, 7730)] + [f"{k}r" for k in range(9310, 9316)]


EXTERNAL = "external (not used to choose)"
#: the shipped network's cached outputs of every set (``bench.fit_pole_verify.network_outputs``)
CACHE = DATA / "pole_verify" / "net_cache_scan"


def scan_sets() -> dict[str, Path]:
    """The development sets (families, then trips) and the external scans last, by name."""
    sets = {f: family_trip(f, 4.0) for f in FAMILIES}
    sets |= {f"trip {k}": trip_dir(DATA / "pole_verify", k, 3.0) for k in DEV_TRIPS}
    sets[EXTERNAL] = family_trip("external", 4.0)
    return sets


def cached_scans(d: np.lib.npyio.NpzFile):
    """Per cached scan of a set: points (N, 3), truth labels, probabilities, network labels."""
    for k in range(int(d["n"])):
        probs = d[f"probs{k}"].astype(np.float32)
        yield d[f"pts{k}"][:, :3], d[f"truth{k}"], probs, probs.argmax(axis=1).astype(np.uint8)


def score(d: np.lib.npyio.NpzFile, bound: float, v: Verifier) -> Score:
    """The default steps with verifier ``v`` and ``bound`` on every cached scan of one set."""
    out = Score()
    for xyz, truth, probs, idx in cached_scans(d):
        lab = net_instances(xyz, idx, probs, 0.0, v, True, widths=WidthBounds(least_m=bound))
        out.add(xyz, truth, encode(*lab), 0.0)
    return out


def thin_candidates(d: np.lib.npyio.NpzFile) -> tuple[int, int, int, int]:
    """Teacher candidates within 60 m: masts, others, and of each those made implausible by
    the width (every second cached scan)."""
    masts = others = thin_masts = thin_others = 0
    for k in range(0, int(d["n"]), 2):
        pts, code = d[f"pts{k}"], d[f"truth{k}"] & 0xFFFF
        probs = d[f"probs{k}"].astype(np.float32)
        idx = probs.argmax(axis=1).astype(np.uint8)
        sc = candidates(pts[:, :3], idx, probs, detect_poles(pts).instance, TeacherConfig())
        for c in sc.candidates:
            if np.hypot(*c.foot) > 60:
                continue
            mast, thin = bool((code[c.points] == 15).mean() >= 0.5), c.mast_p == 0.0
            masts, others = masts + mast, others + (not mast)
            thin_masts, thin_others = (
                thin_masts + (thin and mast),
                thin_others + (thin and not mast),
            )
    return masts, others, thin_masts, thin_others


def teacher_report(sets: dict[str, Path], cache: Path) -> None:
    lines = [
        "# pole_width_teacher",
        "",
        "`python -m bench.experiments.pole_width --teacher`: candidates of the adapt-scans "
        "teacher within 60 m (every second scan; the classical detector's and the shipped "
        "network's instances) and those the width bound (0.20 m) makes implausible, by truth.",
        "",
        "| set | masts | others | implausible masts | implausible others |",
        "|---|---|---|---|---|",
    ]
    for name, trip in sets.items():
        got = thin_candidates(network_outputs(trip, cache, SHIPPED))
        lines.append(f"| {name} | " + " | ".join(str(v) for v in got) + " |")
        print(lines[-1], flush=True)
    write_report("pole_width_teacher", lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, default=CACHE)
    ap.add_argument("--teacher", action="store_true", help="the adapt-scans teacher's candidates")
    a = ap.parse_args()
    sets = scan_sets()
    if a.teacher:
        teacher_report(sets, a.cache)
        return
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
    worst, v = dict.fromkeys(BOUNDS, 0), load_verifier()
    for name, trip in sets.items():
        d = network_outputs(trip, a.cache, SHIPPED)
        got = {b: score(d, b, v) for b in BOUNDS}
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
