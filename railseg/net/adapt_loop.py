"""One round of ``railseg adapt``'s training: seeded crops, a fixed number of steps.

A plain PyTorch loop over :class:`~railseg.net.module.RailSegModule`'s network and loss (no
Lightning trainer: the rounds, relabelling and the time budget belong to
:mod:`railseg.net.adapt`). Crop ``k`` of round ``r`` is drawn from
``numpy.random.default_rng([seed, r, k])``: from the synthetic anchor set with probability
``anchor_share`` (augmented as in training from scratch: other materials and return numbering),
else from a survey tile (the survey's own conventions kept). The learning rate warms up over
the first tenth of the steps and then follows a half cosine to zero. With ``steps`` fixed, the
same seed gives the same weights; under a time budget the number of steps is estimated from
the first :data:`CALIBRATION` steps and the round ends at its deadline at the latest.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import torch

from railseg.net.augment import Augment, augment
from railseg.net.batches import Collate, Sample, make_sample
from railseg.net.module import RailSegModule
from railseg.net.sources import Cloud

#: Steps timed to estimate how many fit in a round's time.
CALIBRATION = 4

#: Crops of the survey's own tiles: its intensity scale and return numbering are kept.
SURVEY_AUGMENT = Augment(
    crop="square",
    crop_min=25.0,
    crop_max=40.0,
    centre_railway=0.7,
    dropout=0.1,
    density_min=0.5,
    intensity_gain=0.1,
    max_points=40_000,
)
#: Crops of the synthetic anchor set: another survey's materials and return numbering.
ANCHOR_AUGMENT = replace(
    SURVEY_AUGMENT,
    crop_max=30.0,
    intensity_gamma=0.5,
    class_intensity=0.7,
    returns_single=0.3,
    returns_drop=0.2,
)


@dataclass
class Round:
    """What one round did."""

    steps: int
    seconds: float
    loss: float  # mean training loss of its last quarter of steps


def lr_at(step: int, total: int, peak: float) -> float:
    """Linear warm-up over the first tenth of ``total`` steps, then a half cosine to zero."""
    warm = max(1, total // 10)
    if step < warm:
        return peak * (step + 1) / warm
    return 0.5 * peak * (1 + math.cos(math.pi * (step - warm) / max(1, total - warm)))


def run_steps(
    module: RailSegModule,
    draw: Callable[[np.random.Generator], Sample | None],
    *,
    seed: int,
    round_index: int,
    lr: float,
    steps: int | None,
    seconds: float,
    tick: Callable[[float], None] | None = None,
    recalibrate: int | None = None,
) -> Round:
    """Train ``module`` in place for ``steps`` steps (None: as many as ``seconds`` allow): step
    ``k`` trains on ``draw(numpy.random.default_rng([seed, round_index, k]))``, a sample of
    :func:`~railseg.net.batches.make_sample` (None: the crop was too small, the step is
    skipped). Under a budget the steps are estimated from the first :data:`CALIBRATION`, and
    with ``recalibrate`` again every that many steps from the rate since then; ``tick`` gets
    the fraction of the round done after each step."""
    coll = Collate(module.net_cfg)
    opt = torch.optim.AdamW(module.parameters(), lr=lr, weight_decay=1e-4)
    module.train(True)
    t0 = time.perf_counter()
    total = steps if steps is not None else 10**9
    losses: list[float] = []
    k, t_cal = 0, 0.0
    while k < total:
        sample = draw(np.random.default_rng([seed, round_index, k]))
        k += 1
        if sample is not None:
            # while calibrating: the warm-up of a round 20 x as long as the calibration
            span = total if total < 10**9 else 20 * CALIBRATION
            for group in opt.param_groups:
                group["lr"] = lr_at(k - 1, span, lr)
            batch = coll([sample])
            logits = module(batch["feats"], batch["tables"])
            loss = module.loss(logits, batch["labels"], batch["weights"])["loss"]
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            losses.append(float(loss.detach()))
        spent = time.perf_counter() - t0
        if steps is None and k == CALIBRATION:  # as many steps as fit, from here on known
            total, t_cal = max(CALIBRATION + 1, int(seconds / max(spent / k, 1e-6))), spent
        if steps is None and recalibrate and k > CALIBRATION and k % recalibrate == 0:
            rate = (spent - t_cal) / (k - CALIBRATION)  # since the first (slow) steps
            total = max(k + 1, k + int((seconds - spent) / max(rate, 1e-6)))
        if steps is None and spent > seconds and k >= CALIBRATION:
            break
        if tick is not None:
            tick(min(1.0, k / total if total < 10**9 else spent / max(seconds, 1e-9)))
    module.eval()
    tail = losses[-max(1, len(losses) // 4) :] if losses else [float("nan")]
    return Round(k, time.perf_counter() - t0, float(np.mean(tail)))


def train_round(
    module: RailSegModule,
    surveys: Sequence[Cloud],
    anchors: Sequence[Cloud],
    *,
    seed: int,
    round_index: int,
    lr: float,
    anchor_share: float,
    steps: int | None,
    seconds: float,
    tick: Callable[[float], None] | None = None,
) -> Round:
    """Train ``module`` in place for ``steps`` steps (None: as many as ``seconds`` allow) on
    crops of the surveys and, with probability ``anchor_share``, of the anchor set
    (:func:`run_steps`)."""

    def draw(rng: np.random.Generator) -> Sample | None:
        from_anchor = bool(anchors) and rng.random() < anchor_share
        pool, aug = (anchors, ANCHOR_AUGMENT) if from_anchor else (surveys, SURVEY_AUGMENT)
        crop, _ = augment(pool[int(rng.integers(len(pool)))], rng, aug)
        if len(crop) < aug.min_points or not (crop.labels != 255).any():
            return None
        return make_sample(crop, module.net_cfg)

    return run_steps(
        module,
        draw,
        seed=seed,
        round_index=round_index,
        lr=lr,
        steps=steps,
        seconds=seconds,
        tick=tick,
    )
