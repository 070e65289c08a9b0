"""Fit the pole verifier (``railseg/scans/pole_verify.py``) on development trips; write its JSON.

Development trips only (seeds 7700-7799, ``python -m synthetic trip --poles many``); the
held-out seeds of ``bench.quality.scan_poles`` (7600, 7601) are never read here. Every scan is
labelled by the shipped network (outputs cached under ``--data``), its mast points grouped into
instances (``railseg.scans.labels.group_instances``), and each instance of >= 10 points gets its
features (``railseg.scans.pole_verify.instance_features``) and a truth label: a mast when at least
half of its points belong to one truth mast instance (the rule of ``railseg.scans.pole_scores``).
With the verifier, network points of a mast probability >= ``--floor`` are mast points too
(``railseg.scans.pole_verify.widen``), here as in ``segment-scans``. A logistic regression
(scikit-learn, on the standardised features and their pairwise products, L2 strength 1/``--c``)
is fitted on the ``--train`` seeds (``railseg.scans.verify_fit.fit``, which
``railseg adapt-scans`` uses too). With ``--hard-negatives``, the truth instances of the
training trips that are not masts (look-alikes, posts, trunks, gantries: every instance of
another code) join the fit as negatives with the network's view of their points, their mean
mast probability drawn from the training masts' (seeded): the network fooled, as it is on
sensors and posts it has not seen, so that the verifier learns to judge them by their shape
and place too. Its threshold is chosen at the pole level: of 0.2, 0.3, ...
0.8, the one of the largest min(pole precision, pole recall) of the
``segment-scans`` default steps on the ``--train`` trips. The ``--val`` seeds report the figures.

    python -m bench.fit_pole_verify --train 7700-7719 --val 7720-7729 --duration 3
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from bench.paths import DATA, ROOT
from railseg.classes import MAST
from railseg.scans.labels import encode, group_instances, net_instances, read_bin
from railseg.scans.pole_scores import PoleCounts, score_poles
from railseg.scans.pole_verify import (
    FEATURES,
    MAST_FLOOR,
    MODEL,
    Verifier,
    instance_features,
    widen,
)
from railseg.scans.verify_fit import THRESHOLDS, fit

HELD_OUT = {7600, 7601}


def seeds(text: str) -> list[str]:
    """``7700-7719``, ``7700,7705`` or with ``r`` (``9300-9305r``: trips drawn with
    ``--randomise``): the trip keys, refusing held-out seeds."""
    out = []
    for part in text.split(","):
        drawn = "r" if part.endswith("r") else ""
        a, _, b = part.removesuffix("r").partition("-")
        out += [f"{k}{drawn}" for k in range(int(a), int(b or a) + 1)]
    held = sorted(HELD_OUT & {int(k.removesuffix("r")) for k in out})
    if held:
        raise SystemExit(f"seeds {held} are held out")
    return out


def trip_dir(root: Path, key: str, duration: float) -> Path:
    """A development trip, generated once (the call of ``bench.quality.scan_poles``; a key
    ending in ``r`` draws the trip with ``--randomise``)."""
    seed, drawn = key.removesuffix("r"), key.endswith("r")
    out = root / f"trip_{seed}_{'r' if drawn else 'many'}_{duration:g}s"
    if not (out / "velodyne").is_dir():
        cmd = [sys.executable, "-m", "synthetic", "trip", str(out), "--seed", seed]
        cmd += ["--duration", str(duration), "--no-progress"]
        cmd += ["--randomise"] if drawn else ["--poles", "many"]
        subprocess.run(cmd, check=True)
    return out


def network_outputs(trip: Path, cache: Path, net_model: Path) -> np.lib.npyio.NpzFile:
    """Points, probabilities (float16) and truth of every scan of ``trip``, cached."""
    dst = cache / f"{trip.name}.npz"
    if not dst.is_file():
        from railseg.net.runtime import OnnxSegmenter

        net = OnnxSegmenter(net_model, threads=2, preset="scan")
        d = {}
        scans = sorted((trip / "velodyne").glob("*.bin"))
        for k, scan in enumerate(scans):
            pts = read_bin(scan)
            _, probs = net.predict(pts[:, :3], pts[:, 3])
            d[f"pts{k}"], d[f"probs{k}"] = pts, probs.astype(np.float16)
            d[f"truth{k}"] = np.fromfile(trip / "labels" / f"{scan.stem}.label", np.uint32)
        cache.mkdir(parents=True, exist_ok=True)
        np.savez(dst, n=len(scans), **d)
    return np.load(dst)


def _truth(inst: np.ndarray, ids: np.ndarray, truth: np.ndarray) -> list[bool]:
    """Per instance: do at least half of its points belong to one truth mast instance?"""
    t_inst = np.where((truth & 0xFFFF) == 15, truth >> 16, 0)
    out = []
    for i in ids:
        tid, share = np.unique(t_inst[inst == i], return_counts=True)
        out.append((share[tid > 0].max() if (tid > 0).any() else 0) >= 0.5 * share.sum())
    return out


def _scans(d: np.lib.npyio.NpzFile, floor: float):
    """Per cached scan: points, probabilities, truth and the network's labels widened."""
    for k in range(int(d["n"])):
        xyz, probs, truth = d[f"pts{k}"][:, :3], d[f"probs{k}"].astype(np.float32), d[f"truth{k}"]
        yield xyz, probs, truth, widen(probs.argmax(axis=1).astype(np.uint8), probs, floor)


def instance_table(d: np.lib.npyio.NpzFile, floor: float) -> tuple[np.ndarray, np.ndarray]:
    """Features (K, F) and truth (K,) of the network's instances of every scan of a trip."""
    rows, ys = [], []
    for xyz, probs, truth, idx in _scans(d, floor):
        inst = group_instances(xyz, idx == MAST)
        ids, feats = instance_features(xyz, idx, probs, inst)
        rows.append(feats)
        ys.extend(_truth(inst, ids, truth))
    return np.concatenate(rows), np.asarray(ys, bool)


def lookalike_table(d: np.lib.npyio.NpzFile, floor: float, max_range: float = 60.0) -> np.ndarray:
    """Features (K, F) of the truth instances of every scan of a trip that are not masts
    (instances of another code, within ``max_range``), with the network's labels around them."""
    rows = []
    for xyz, probs, truth, idx in _scans(d, floor):
        code, tid = truth & 0xFFFF, (truth >> 16).astype(np.int64)
        inst = np.where((code != 15) & (tid > 0), tid, 0)
        _, feats = instance_features(xyz, idx, probs, inst)
        rows.append(feats[feats[:, FEATURES.index("range_m")] <= max_range])
    return np.concatenate(rows) if rows else np.zeros((0, len(FEATURES)))


def fooled(x: np.ndarray, y: np.ndarray, hard: np.ndarray, seed: int = 0) -> np.ndarray:
    """``hard`` negatives with their mean mast probability drawn from the masts' of ``x``."""
    out = hard.copy()
    rng = np.random.default_rng(seed)
    col = FEATURES.index("mast_prob")
    out[:, col] = rng.choice(x[y, col], len(out)) if y.any() and len(out) else out[:, col]
    return out


def _pr(p: np.ndarray, y: np.ndarray, t: float) -> list[float]:
    keep = p >= t
    tp = (y & keep).sum()
    return [round(float(tp / max(keep.sum(), 1)), 3), round(float(tp / max(y.sum(), 1)), 3)]


def pole_scores(trips: list, v: Verifier, floor: float) -> list[float]:
    """Pole precision and recall (``railseg.scans.pole_scores``) of the segment-scans default steps
    (verifier and portal merge) on the cached network outputs of ``trips``."""
    counts = PoleCounts()
    for d in trips:
        for k in range(int(d["n"])):
            xyz, truth = d[f"pts{k}"][:, :3], d[f"truth{k}"]
            probs = d[f"probs{k}"].astype(np.float32)
            idx = probs.argmax(axis=1).astype(np.uint8)
            out = net_instances(xyz, idx, probs, 0.0, v, True, floor)
            counts += score_poles(xyz, truth, encode(*out))
    return [round(counts.precision, 3), round(counts.recall, 3)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train", type=seeds, default=seeds("7700-7719"))
    ap.add_argument("--val", type=seeds, default=seeds("7720-7729"))
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--data", type=Path, default=DATA / "pole_verify")
    ap.add_argument("--model", type=Path, default=ROOT / "railseg/models/scan.onnx")
    ap.add_argument("--c", type=float, default=0.1, help="inverse L2 strength")
    ap.add_argument(
        "--floor", type=float, default=MAST_FLOOR, help="railseg.scans.pole_verify.widen"
    )
    ap.add_argument("--out", type=Path, default=MODEL)
    ap.add_argument(
        "--hard-negatives",
        action="store_true",
        help="the training trips' non-mast truth instances as negatives, the network fooled",
    )
    a = ap.parse_args()
    cache = a.data / f"net_cache_{a.model.stem}"  # each model's outputs apart
    data = {
        s: network_outputs(trip_dir(a.data, s, a.duration), cache, a.model) for s in a.train + a.val
    }
    tables = {s: instance_table(d, a.floor) for s, d in data.items()}
    command = "python -m bench.fit_pole_verify " + " ".join(sys.argv[1:])
    x, y = (np.concatenate([tables[s][i] for s in a.train]) for i in (0, 1))
    xv, yv = (np.concatenate([tables[s][i] for s in a.val]) for i in (0, 1))
    n_hard = 0
    if a.hard_negatives:
        hard = fooled(x, y, np.concatenate([lookalike_table(data[s], a.floor) for s in a.train]))
        n_hard = len(hard)
        x, y = np.concatenate([x, hard]), np.concatenate([y, np.zeros(n_hard, bool)])
    v = fit(x, y, a.c)
    pole = {
        t: pole_scores([data[s] for s in a.train], replace(v, threshold=t), a.floor)
        for t in THRESHOLDS
    }
    v = replace(v, threshold=max(THRESHOLDS, key=lambda t: (min(pole[t]), t)))
    val = [data[s] for s in a.val]
    fit_rep = {
        "train_seeds": a.train,
        "val_seeds": a.val,
        "c": a.c,
        "floor": a.floor,
        "command": command,
        "train_masts_others": [int(y.sum()), int((~y).sum())],
        "hard_negatives": n_hard,
        "val_masts_others": [int(yv.sum()), int((~yv).sum())],
        "pole_precision_recall_by_threshold_train": {f"{t:.1f}": pole[t] for t in pole},
        "train_instance_precision_recall": _pr(v.probability(x), y, v.threshold),
        "val_instance_precision_recall": _pr(v.probability(xv), yv, v.threshold),
        "val_pole_precision_recall": pole_scores(val, v, a.floor),
    }
    out = {"features": list(FEATURES)} | v.to_json()
    print(json.dumps(fit_rep))
    a.out.write_text(json.dumps(out | {"fit": fit_rep}, indent=1) + "\n")


if __name__ == "__main__":
    main()
