"""Fitting the pole verifier (:class:`railseg.scans.pole_verify.Verifier`) on labelled instances.

A logistic regression (scikit-learn, deterministic) on the standardised instance features
(:func:`railseg.scans.pole_verify.instance_features`) and their pairwise products
(:func:`~railseg.scans.pole_verify.expand`), L2 strength 1/``c``. ``bench/fit_pole_verify.py``
fits the shipped verifier with it on truth; ``railseg adapt-scans`` on a trip's own teacher
(:mod:`railseg.scans.adapt_teacher`), where the threshold is the one of the largest
min(precision, recall) over the teacher's instances (:func:`best_threshold`).
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from railseg.io.atomic import atomic_path
from railseg.scans.pole_verify import FEATURES, Verifier, expand

#: thresholds tried by :func:`best_threshold`
THRESHOLDS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)


def fit(x: np.ndarray, y: np.ndarray, c: float = 0.1) -> Verifier:
    """Logistic regression on the expanded standardised features (threshold 0.5)."""
    from sklearn.linear_model import LogisticRegression

    mean, scale = x.mean(0), np.maximum(x.std(0), 1e-6)
    clf = LogisticRegression(C=c, max_iter=5000).fit(expand((x - mean) / scale), y)
    return Verifier(mean, scale, clf.coef_[0], float(clf.intercept_[0]), 0.5)


def precision_recall(p: np.ndarray, y: np.ndarray, t: float) -> tuple[float, float]:
    """Instance precision and recall of accepting ``p >= t`` against ``y``."""
    keep = p >= t
    tp = float((y & keep).sum())
    return tp / max(int(keep.sum()), 1), tp / max(int(y.sum()), 1)


def best_threshold(v: Verifier, x: np.ndarray, y: np.ndarray) -> Verifier:
    """``v`` with the threshold of :data:`THRESHOLDS` of the largest min(precision, recall)."""
    p = v.probability(x)
    best = max(THRESHOLDS, key=lambda t: (min(precision_recall(p, y, t)), t))
    return replace(v, threshold=best)


def write_verifier(path: Path, v: Verifier, fit_report: dict) -> None:
    """The verifier's JSON (as :func:`railseg.scans.pole_verify.load_verifier` reads it),
    atomically."""
    out = {"features": list(FEATURES)} | v.to_json() | {"fit": fit_report}
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(out, indent=1) + "\n")
