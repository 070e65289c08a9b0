"""``railseg adapt-scans``' training: one round over the teacher's scans, and the verifier's refit.

:func:`train_scan_round` is, like :func:`railseg.net.adapt_loop.train_round`, a
:func:`~railseg.net.adapt_loop.run_steps` loop, for the ``scan`` preset
(range crops of 40-80 m about the sensor as in ``configs/net_scan.yaml``, every BatchNorm
frozen, the same warm-up and cosine rate; the steps estimated from the first
:data:`~railseg.net.adapt_loop.CALIBRATION` steps and again every :data:`RECALIBRATION`): crop
``k`` of round ``r`` is drawn from ``numpy.random.default_rng([seed, r, k])``, so fixed
``steps`` and the same seed give the same weights. :func:`refit_verifier` fits the pole
verifier on the adapted model's own instances, each labelled by the teacher
(:func:`railseg.scans.adapt_teacher.instance_truth`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from railseg.classes import IGNORE_INDEX, MAST
from railseg.net.adapt_loop import Round, run_steps
from railseg.net.augment import Augment, augment
from railseg.net.batches import Sample, make_sample
from railseg.net.module import RailSegModule
from railseg.net.sources import Cloud
from railseg.scans.adapt_teacher import instance_truth
from railseg.scans.labels import group_instances
from railseg.scans.pole_verify import FEATURES, MAST_FLOOR, Verifier, instance_features, widen
from railseg.scans.verify_fit import best_threshold, fit, precision_recall

#: range crops of the trip's scans (the sensor's own conventions kept, a little varied)
SCAN_AUGMENT = Augment(
    crop="range",
    crop_min=40.0,
    crop_max=80.0,
    centre_railway=0.0,
    rotate_deg=10.0,
    flip=True,
    dropout=0.1,
    density_min=0.5,
    intensity_gain=0.1,
    intensity_gamma=0.3,
    max_points=40_000,
)
#: cross-entropy weights of other, rail, contact wire, catenary wire, mast (configs/net_scan.yaml)
CLASS_WEIGHTS = [1.0, 2.0, 2.0, 2.0, 4.0]
#: every this many steps the number of steps is estimated again from the rate since
#: CALIBRATION (the first steps are slower, and the rate varies with the crops and the load:
#: on the first estimate alone, a 15-minute run on trip 8801 ended after 7.0 minutes)
RECALIBRATION = 24
#: the fewest teacher instances of each kind the verifier is refitted on (else: the base's):
#: as many as the regression has coefficients (11 features and their 66 products). With 10,
#: a 2-minute trip (seed 8803) gave 30 negatives, and its refit verifier scored worse on the
#: trip's truth than the base's (pole precision 0.929 against 0.945, every fifth scan)
MIN_INSTANCES = len(FEATURES) * (len(FEATURES) + 3) // 2


def train_scan_round(
    module: RailSegModule,
    scans: Sequence[Cloud],
    *,
    seed: int,
    round_index: int,
    lr: float,
    steps: int | None,
    seconds: float,
    tick: Callable[[float], None] | None = None,
) -> Round:
    """Train ``module`` in place on crops of ``scans`` for ``steps`` steps (None: as many as
    ``seconds`` allow); ``tick`` gets the fraction of the round done."""
    cfg = module.net_cfg

    def draw(rng: np.random.Generator) -> Sample | None:
        crop, _ = augment(scans[int(rng.integers(len(scans)))], rng, SCAN_AUGMENT)
        if len(crop) < SCAN_AUGMENT.min_points or not (crop.labels != IGNORE_INDEX).any():
            return None
        return make_sample(crop, cfg)

    return run_steps(
        module,
        draw,
        seed=seed,
        round_index=round_index,
        lr=lr,
        steps=steps,
        seconds=seconds,
        tick=tick,
        recalibrate=RECALIBRATION,
    )


@dataclass
class VerifierFit:
    """The refitted verifier (None: too few instances; the base's is kept) and its figures."""

    verifier: Verifier | None
    positives: int
    negatives: int
    precision_recall: tuple[float, float] | None


def instance_rows(
    xyz: np.ndarray, idx: np.ndarray, probs: np.ndarray, labels: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Features and teacher truth (1, 0; unsure left out) of a model's instances of one scan
    (widened to the verifier's floor and grouped as ``segment-scans`` does)."""
    wide = widen(idx, probs, MAST_FLOOR)
    inst = group_instances(xyz, wide == MAST)
    ids, feats = instance_features(xyz, wide, probs, inst)
    y = instance_truth(inst, ids, labels, labels == MAST)
    return feats[y >= 0], y[y >= 0]


def refit_verifier(rows: list[tuple[np.ndarray, np.ndarray]], c: float = 0.1) -> VerifierFit:
    """The verifier fitted on ``rows`` (features, truth) with the best threshold, or None
    where either kind has fewer than :data:`MIN_INSTANCES` instances."""
    x = np.concatenate([r[0] for r in rows]) if rows else np.zeros((0, len(FEATURES)))
    y = np.concatenate([r[1] for r in rows]).astype(bool) if rows else np.zeros(0, bool)
    pos, neg = int(y.sum()), int((~y).sum())
    if pos < MIN_INSTANCES or neg < MIN_INSTANCES:
        return VerifierFit(None, pos, neg, None)
    v = best_threshold(fit(x, y, c), x, y)
    pr = precision_recall(v.probability(x), y, v.threshold)
    return VerifierFit(v, pos, neg, (round(pr[0], 4), round(pr[1], 4)))
