"""``railseg adapt``: the ALS network fine-tuned on a survey's own, unlabelled tiles.

1. **Teacher.** The classical pipeline labels every tile (it estimates its bands from the
   data, so it holds on any survey), and with ``teacher = "auto"`` (the default) the base
   model's labels are blended in where the rules show no sign of it being wrong (the
   ``--method auto`` blend, :func:`railseg.crosscheck.auto_checks`); the points of confidence
   ``min_confidence`` or more are the first round's labels (the rest is ignored). A survey in
   which the rules find no railway at all has nothing to adapt to: one line, no model.
2. **Rounds.** Each round fine-tunes the network (from ``base``, every BatchNorm frozen) on
   crops of the tiles mixed with the synthetic anchor set (:mod:`railseg.net.anchor`,
   ``anchor_share`` of the crops), for its share of the time budget
   (:mod:`railseg.net.adapt_loop`). Between rounds the student relabels the tiles: the next
   round trains on the points where student and teacher agree, and where the teacher is not
   confident, on those the student gives ``student_confidence`` or more; points where they
   disagree are left out.
3. **Card.** The last model's agreement with the teacher per class (IoU over the teacher's
   confident points, :func:`railseg.agreement.agreement`), the tiles, minutes, rounds and
   steps go into the ONNX metadata (``card``) and a JSON file beside the model.

The model is written atomically and loaded back and checked before it replaces ``out``;
Ctrl-C leaves no partial model.
"""

from __future__ import annotations

import json
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from railseg import agreement as ag
from railseg.classes import IGNORE_INDEX, RAILWAY_INDICES
from railseg.classical.config import ClassicalConfig
from railseg.crosscheck import auto_checks
from railseg.errors import InputError, RailsegError
from railseg.io.atomic import atomic_path
from railseg.net.adapt_loop import train_round
from railseg.net.anchor import ANCHOR, load_anchor
from railseg.net.ckpt_export import write_checked
from railseg.net.config import NetRunConfig
from railseg.net.export import example_inputs, export_onnx
from railseg.net.module import RailSegModule, initial_model
from railseg.net.runtime import OnnxSegmenter
from railseg.net.sources import Cloud, confidence_labels, read_als

#: The model ``adapt`` starts from unless given ``--base``.
BASE = Path(__file__).resolve().parents[1] / "models" / "als.onnx"
#: Seconds of the budget kept for the final model's export and check, and for the start of
#: the process before the budget is counted (imports: about 5 s on 2 cores).
WRITE_SECONDS = 15.0
#: Cross-entropy weights of other, rail, contact wire, catenary wire, mast (as in training).
CLASS_WEIGHTS = [1.0, 2.0, 4.0, 4.0, 2.0]


@dataclass
class AdaptOptions:
    """Settings of one adaptation (``railseg adapt`` options; the rest are defaults)."""

    minutes: float = 15.0
    seed: int = 0
    rounds: int = 3
    steps: int | None = None  # per round; None: as many as the time allows
    base: Path = BASE
    anchor: Path = ANCHOR
    min_confidence: float = 0.5
    student_confidence: float = 0.9
    # the base's railway labels under this probability take the rules' (with teacher "auto")
    auto_min_probability: float = NetRunConfig().auto_min_probability
    anchor_share: float = 0.25
    # the first round's labels: "auto" (the base model where the rules show no sign of it
    # being wrong, the rules elsewhere: railseg.agreement) or "rules" (the classical teacher's)
    teacher: str = "auto"
    lr: float = 0.002
    threads: int = 2


@dataclass
class Survey:
    """One tile: its cloud (labels: the current round's) and the teacher's labels."""

    path: Path
    cloud: Cloud
    teacher: np.ndarray  # training indices (N,): the rules'
    teacher_probs: np.ndarray  # (N, K)
    target: np.ndarray  # the first round's labels (the rules', or the auto blend's)
    sure: np.ndarray  # bool (N,): the confident points of ``target``


@dataclass
class Card:
    """What an adaptation did (stored with the model)."""

    base: str
    tiles: list[str]
    points: int
    minutes: float
    rounds: int
    steps: list[int]
    seed: int
    anchor_crops: int
    agreement: dict[str, float | None]  # pooled over the tiles
    agreement_per_tile: dict[str, dict[str, float | None]] = field(default_factory=dict)
    labelled_share: list[float] = field(default_factory=list)  # per round, of all points


Progress = Callable[[str, float], None]


def teach(
    paths: list[Path], cfg: ClassicalConfig, opts: AdaptOptions, base: OnnxSegmenter | None = None
) -> list[Survey]:
    """Each tile read once and labelled by the teacher (with ``base``, the auto blend of it and
    the rules); an error when the rules find no railway."""
    from railseg.classical import classify

    out = []
    for path in paths:
        cloud, codes = read_als(path)
        tracks: list = []
        idx, probs = classify(cloud.xyz, codes, cfg, tracks=tracks)
        target, target_probs = idx, probs
        if base is not None:
            n, nprobs = base.predict(
                cloud.xyz, cloud.intensity, cloud.return_number, cloud.number_of_returns
            )
            conf = opts.min_confidence
            least = opts.auto_min_probability
            why, also = auto_checks(
                cloud.xyz, n, idx, probs, tracks, conf, cfg.rails, nprobs, least
            )
            target, target_probs = ag.blend(n, nprobs, idx, probs, sorted(why), also)
        cloud.labels, cloud.weights = confidence_labels(target, target_probs, opts.min_confidence)
        sure = cloud.labels != IGNORE_INDEX
        out.append(Survey(path, cloud, idx, probs, np.asarray(target), sure))
    if not any(np.isin(s.teacher, RAILWAY_INDICES).any() for s in out):
        raise RailsegError(
            f"the classical teacher finds no railway in any of the {len(out)} tile(s); "
            "nothing to adapt to (no model written)"
        )
    return out


def check_base(path: Path) -> None:
    """``--base`` must be an ALS model of this railseg (an :class:`InputError` otherwise)."""
    seg = OnnxSegmenter(path, threads=1)
    if seg.preset != "als":
        raise InputError(path, f"a {seg.preset} model, not an ALS model (--base)")


def relabel(surveys: list[Survey], model_file: Path, opts: AdaptOptions) -> list[dict]:
    """The student's labels of every tile (in place, for the next round); returns each tile's
    agreement with the teacher."""
    seg = OnnxSegmenter(model_file, threads=opts.threads)
    agree = []
    for s in surveys:
        c = s.cloud
        idx, probs = seg.predict(c.xyz, c.intensity, c.return_number, c.number_of_returns)
        agree.append(ag.agreement(idx, s.teacher, s.teacher_probs, opts.min_confidence))
        conf = probs[np.arange(len(idx)), idx]
        both = s.sure & (idx == s.target)
        student = ~s.sure & (conf >= opts.student_confidence)
        keep = both | student
        c.labels = np.where(keep, idx, IGNORE_INDEX).astype(np.uint8)
        c.weights = np.where(keep, 1.0, 0.0).astype(np.float32)
    return agree


def pooled(surveys: list[Survey], per_tile: list[dict]) -> dict[str, float | None]:
    """The agreement of all tiles' points together (each tile's weighted by its points)."""
    names = list(per_tile[0]) if per_tile else []
    out: dict[str, float | None] = {}
    for name in names:
        vals = [(t[name], len(s.cloud)) for s, t in zip(surveys, per_tile, strict=True)]
        got = [(v, n) for v, n in vals if v is not None]
        out[name] = None if not got else float(sum(v * n for v, n in got) / sum(n for _, n in got))
    return out


def adapt(
    paths: list[Path],
    out: Path,
    cfg: ClassicalConfig,
    opts: AdaptOptions,
    progress: Progress | None = None,
) -> Card:
    """Adapt the network to ``paths`` and write it to ``out`` (module docstring)."""
    t0 = time.perf_counter()
    budget = opts.minutes * 60.0 - WRITE_SECONDS
    say = progress or (lambda what, frac: None)
    check_base(opts.base)
    say("teacher labels", 0.0)
    base = OnnxSegmenter(opts.base, threads=opts.threads) if opts.teacher == "auto" else None
    surveys = teach(paths, cfg, opts, base)
    anchors = load_anchor(opts.anchor) if opts.anchor_share > 0 else []
    module = RailSegModule(preset="als", lr=opts.lr, class_weights=CLASS_WEIGHTS, freeze_norm=True)
    init = initial_model(opts.base)
    module.net_cfg = init.cfg
    module.model = init
    steps, shares, per_tile = [], [], []
    with tempfile.TemporaryDirectory(prefix="railseg-adapt-") as tmp:
        student = Path(tmp) / "student.onnx"
        # one relabelling pass over the tiles: estimated (the network at about 0.25 Mpts/s,
        # an export), then measured
        pass_seconds = sum(len(s.cloud) for s in surveys) / 2.5e5 + 5.0
        for r in range(opts.rounds):
            shares.append(float(np.mean(np.concatenate([s.cloud.labels != 255 for s in surveys]))))
            left = budget - (time.perf_counter() - t0) - pass_seconds * (opts.rounds - r)
            seconds = max(left / (opts.rounds - r), 1.0)
            done = train_round(
                module,
                [s.cloud for s in surveys],
                anchors,
                seed=opts.seed,
                round_index=r,
                lr=opts.lr,
                anchor_share=opts.anchor_share,
                steps=opts.steps,
                seconds=seconds,
                tick=lambda f, r=r: say(f"round {r + 1}/{opts.rounds}", (r + f) / opts.rounds),
            )
            steps.append(done.steps)
            t_pass = time.perf_counter()
            export_onnx(module.model, student, example_inputs(module.net_cfg))
            say(f"round {r + 1}/{opts.rounds}: the student relabels", (r + 1) / opts.rounds)
            per_tile = relabel(surveys, student, opts)
            pass_seconds = time.perf_counter() - t_pass
    card = Card(
        base=str(opts.base),
        tiles=[str(s.path) for s in surveys],
        points=int(sum(len(s.cloud) for s in surveys)),
        minutes=round((time.perf_counter() - t0) / 60.0, 2),
        rounds=opts.rounds,
        steps=steps,
        seed=opts.seed,
        anchor_crops=len(anchors),
        agreement=pooled(surveys, per_tile),
        agreement_per_tile={s.path.name: t for s, t in zip(surveys, per_tile, strict=True)},
        labelled_share=[round(v, 4) for v in shares],
    )
    write_model(module, out, card)
    return card


def write_model(module: RailSegModule, out: Path, card: Card) -> None:
    """The model with its card in the ONNX metadata, checked before it replaces ``out``; the
    card also as ``out`` with the suffix ``.json``."""
    text = json.dumps(asdict(card), indent=2)
    write_checked(module.model, out, {"card": text})
    with atomic_path(out.with_suffix(".json")) as tmp:
        tmp.write_text(text + "\n")
