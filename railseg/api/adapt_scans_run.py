"""``railseg adapt-scans``: the scan network fine-tuned on one trip's own scans, by its map.

1. **Teacher** (:mod:`railseg.scans.adapt_teacher`): up to ``max_scans`` scans, evenly spread,
   are labelled once by the base network and the classical pole detector: their candidates
   and the network's confident context.
2. **Placement** (:mod:`railseg.api.adapt_place`): round 1 places each scan by the GNSS fixes
   and the map's rail direction; a round 2 (``rounds`` 2) by the streaming localizer with the
   round-1 model's landmarks. The map's masts judge the candidates anew at each placement.
3. **Rounds**: each round fine-tunes the network (from ``base``, every BatchNorm frozen; the
   second from the first's weights) on range crops of the teacher's scans
   (:func:`railseg.api.adapt_scans_train.train_scan_round`), for its share of the budget.
4. **Verifier**: the pole verifier is refitted on the adapted model's instances of up to
   ``verify_scans`` of the teacher's scans, each labelled by the teacher; it is written beside
   the model as ``MODEL.verify.json`` (the base's is copied where either kind has fewer
   instances than the regression has coefficients:
   :data:`railseg.api.adapt_scans_train.MIN_INSTANCES`).
5. **Card**: ONNX metadata ``card`` and ``MODEL.json``.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import onnx
from scipy.spatial import cKDTree

from railseg.api.adapt_place import gnss_poses, replay_poses
from railseg.api.adapt_scans_train import (
    CLASS_WEIGHTS,
    instance_rows,
    refit_verifier,
    train_scan_round,
)
from railseg.errors import InputError
from railseg.io.atomic import atomic_path
from railseg.localization.railmap import RailMap
from railseg.localization.trip_io import Trip
from railseg.net.export import example_inputs, export_onnx
from railseg.net.module import RailSegModule, initial_model
from railseg.net.runtime import OnnxSegmenter
from railseg.net.sources import Cloud
from railseg.scans.adapt_teacher import (
    ScanCandidates,
    TeacherConfig,
    Verdicts,
    candidates,
    lateral_limit,
    place,
    scan_labels,
    verdicts,
)
from railseg.scans.labels import label_scan
from railseg.scans.pole_verify import MODEL as BASE_VERIFIER
from railseg.scans.pole_verify import Verifier, beside, load_verifier
from railseg.scans.verify_fit import write_verifier

#: seconds kept for the final export, the check and the verifier (besides its pass)
WRITE_SECONDS = 15.0
Progress = Callable[[str, float], None]


@dataclass
class ScanAdaptOptions:
    """Settings of one ``adapt-scans`` run (the command's options; the rest defaults)."""

    minutes: float = 15.0
    seed: int = 0
    rounds: int = 1
    steps: int | None = None
    base: Path = Path()
    base_verifier: Path = BASE_VERIFIER
    max_scans: int = 400
    verify_scans: int = 120
    lr: float = 0.002
    threads: int = 2
    teacher: TeacherConfig = field(default_factory=TeacherConfig)


@dataclass
class ScanCard:
    """What an ``adapt-scans`` run did (stored with the model)."""

    base: str
    trip: str
    scans: int
    scans_used: int
    minutes: float
    rounds: int
    steps: list[int]
    seed: int
    map_masts: int
    placement: list[str]
    candidates: list[dict]  # per round: positives, negatives, unsure, agreed, by source
    labelled_share: list[float]
    replay_placed: int | None
    verifier: dict
    teacher: dict
    seconds: dict  # teacher, each round's training, replay, verifier


@dataclass
class TripScan:
    """One teacher scan: its cloud (labels: the current round's) and its candidates."""

    k: int
    cloud: Cloud
    cand: ScanCandidates


def teach(
    trip: Trip,
    picks: np.ndarray,
    base: OnnxSegmenter,
    cfg: TeacherConfig,
    verifier: Verifier | None = None,
) -> list[TripScan]:
    """Every picked scan read once, labelled by the base network and the classical detector
    (``verifier``: the base's, for the candidates' plausibility)."""
    out = []
    for k in picks:
        pts = trip.scan(int(k))
        if len(pts) < 64:
            continue
        idx, probs = base.predict(pts[:, :3], pts[:, 3])
        cls = label_scan(pts, "classical") >> 16  # the classical detector's instances
        cand = candidates(pts[:, :3], idx, probs, cls, cfg, verifier)
        n = len(pts)
        cloud = Cloud(
            trip.scans[int(k)].stem,
            np.ascontiguousarray(pts[:, :3]),
            np.ascontiguousarray(pts[:, 3]),
            None,
            None,
            np.zeros(n, np.uint8),
            np.zeros(n, np.float32),
        )
        out.append(TripScan(int(k), cloud, cand))
    return out


def label_all(
    scans: list[TripScan], poses: np.ndarray, rmap: RailMap, cfg: TeacherConfig
) -> Verdicts:
    """Every teacher scan labelled at ``poses`` (in place) by ``rmap``'s masts; the counts."""
    masts = cKDTree(rmap.poles) if len(rmap.poles) else None
    limit = lateral_limit(rmap.nearest(rmap.poles)[2] if len(rmap.poles) else [], cfg)
    total = Verdicts()
    for s in scans:
        lateral = None
        if s.cand.candidates:
            feet = np.array([c.foot for c in s.cand.candidates])
            lateral = rmap.nearest(place(feet, poses[s.k]))[2]
        v = verdicts(s.cand, poses[s.k], masts, cfg, lateral, limit)
        s.cloud.labels, s.cloud.weights, counts = scan_labels(s.cloud.xyz, s.cand, v, cfg)
        total += counts
    return total


def spread(n: int, most: int) -> np.ndarray:
    """Up to ``most`` scan indices of ``n``, evenly spread."""
    return np.unique(np.linspace(0, n - 1, min(n, most)).round().astype(np.int64))


def adapt_scans(
    trip: Trip, rmap: RailMap, out: Path, opts: ScanAdaptOptions, progress: Progress | None = None
) -> ScanCard:
    """Adapt the scan network to ``trip`` and write it to ``out`` (module docstring)."""
    t0 = time.perf_counter()
    budget = opts.minutes * 60.0 - WRITE_SECONDS
    say = progress or (lambda what, frac: None)
    base = OnnxSegmenter(opts.base, threads=opts.threads, preset="scan")
    say("teacher labels", 0.0)
    t_teach = time.perf_counter()
    picks = spread(len(trip), opts.max_scans)
    scans = teach(trip, picks, base, opts.teacher, load_verifier(opts.base_verifier))
    took = {"teacher": round(time.perf_counter() - t_teach, 1)}
    per_scan = took["teacher"] / max(len(scans), 1)
    poses = gnss_poses(trip, rmap)
    module = RailSegModule(preset="scan", lr=opts.lr, class_weights=CLASS_WEIGHTS, freeze_norm=True)
    module.model = init = initial_model(opts.base)
    module.net_cfg = init.cfg
    steps, counts, shares, placement, placed = [], [], [], [], None
    verify_picks = scans[:: max(1, len(scans) // max(opts.verify_scans, 1))][: opts.verify_scans]
    verify_seconds = per_scan * len(verify_picks) + 10.0
    replay_seconds = 0.12 * len(trip) + 10.0
    with tempfile.TemporaryDirectory(prefix="railseg-adapt-scans-") as tmp:
        for r in range(opts.rounds):
            if r == 1:
                student = Path(tmp) / "round1.onnx"
                export_onnx(module.model, student, example_inputs(module.net_cfg))
                say("round 2: the replay places the scans", 1 / opts.rounds)
                t_rep = time.perf_counter()
                poses, placed = replay_poses(trip, student, poses, opts.seed, opts.threads)
                took["replay"] = round(time.perf_counter() - t_rep, 1)
            placement.append("gnss" if r == 0 else "replay")
            total = label_all(scans, poses, rmap, opts.teacher)
            counts.append(asdict(total))
            shares.append(float(np.mean(np.concatenate([s.cloud.weights > 0 for s in scans]))))
            later = replay_seconds * (opts.rounds - r - 1)
            left = budget - (time.perf_counter() - t0) - verify_seconds - later
            seconds = max(left / (opts.rounds - r), 1.0)
            done = train_scan_round(
                module,
                [s.cloud for s in scans],
                seed=opts.seed,
                round_index=r,
                lr=opts.lr,
                steps=opts.steps,
                seconds=seconds,
                tick=lambda f, r=r: say(f"round {r + 1}/{opts.rounds}", (r + f) / opts.rounds),
            )
            steps.append(done.steps)
            took[f"round {r + 1}"] = round(done.seconds, 1)
        say("the pole verifier", 1.0)
        t_ver = time.perf_counter()
        final = Path(tmp) / "final.onnx"
        export_onnx(module.model, final, example_inputs(module.net_cfg))
        seg = OnnxSegmenter(final, threads=opts.threads, preset="scan")
        rows = []
        for s in verify_picks:
            idx, probs = seg.predict(s.cloud.xyz, s.cloud.intensity)
            rows.append(instance_rows(s.cloud.xyz, idx, probs, s.cloud.labels))
        vfit = refit_verifier(rows)
        took["verifier"] = round(time.perf_counter() - t_ver, 1)
        card = ScanCard(
            base=str(opts.base),
            trip=str(trip.root),
            scans=len(trip),
            scans_used=len(scans),
            minutes=round((time.perf_counter() - t0) / 60.0, 2),
            rounds=opts.rounds,
            steps=steps,
            seed=opts.seed,
            map_masts=len(rmap.poles),
            placement=placement,
            candidates=counts,
            labelled_share=[round(v, 4) for v in shares],
            replay_placed=placed,
            verifier={
                "refitted": vfit.verifier is not None,
                "positives": vfit.positives,
                "negatives": vfit.negatives,
                "instance_precision_recall": vfit.precision_recall,
                "scans": len(verify_picks),
                "file": beside(out).name,
            },
            teacher=asdict(opts.teacher),
            seconds=took,
        )
        write_model(final, out, card, vfit.verifier, opts.base_verifier)
    return card


def write_model(
    final: Path, out: Path, card: ScanCard, verifier: object, base_verifier: Path
) -> None:
    """The verifier (or a copy of the base's), the card and then the model (``final`` with the
    card in its metadata, loaded back and checked before it replaces ``out``), each atomically;
    the model last, so that no model stands without its verifier."""
    text = json.dumps(asdict(card), indent=2)
    vpath = beside(out)
    if verifier is not None:
        write_verifier(vpath, verifier, {"adapt_scans": card.trip, **card.verifier})
    else:
        with atomic_path(vpath) as tmp:
            shutil.copyfile(base_verifier, tmp)
    with atomic_path(out.with_suffix(".json")) as tmp:
        tmp.write_text(text + "\n")
    model = onnx.load(str(final))
    entry = model.metadata_props.add()
    entry.key, entry.value = "card", text
    with atomic_path(out) as tmp:
        onnx.save(model, str(tmp))
        try:
            OnnxSegmenter(tmp, threads=1, preset="scan")
        except InputError as exc:
            raise InputError(out, exc.problem) from None
