"""The ALS masts completed up their column (railseg/net/columns.py)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from railseg.classes import CONTACT_WIRE, MAST, NUM_CLASSES, OTHER, RAIL
from railseg.net.columns import MastColumnConfig, complete_masts


def _scene(upper_p: float, lower_p: float, seed: int = 0):
    """Flat ground (z 0) on a 6 m square and a 0.3 m column 8 m tall at the origin, the
    network sure of its upper half (``upper_p``) and not of its lower (``lower_p``)."""
    rng = np.random.default_rng(seed)
    ground = np.column_stack([rng.uniform(-3, 3, (3000, 2)), rng.normal(0, 0.02, 3000)])
    z = np.linspace(0.05, 8.0, 120)
    ang = rng.uniform(0, 2 * np.pi, 120)
    column = np.column_stack([0.15 * np.cos(ang), 0.15 * np.sin(ang), z])
    xyz = np.vstack([ground, column])
    probs = np.zeros((len(xyz), NUM_CLASSES), np.float32)
    probs[:, OTHER] = 1.0
    col = np.arange(len(ground), len(xyz))
    p = np.where(z > 4.0, upper_p, lower_p)
    probs[col, MAST], probs[col, OTHER] = p, 1 - p
    return xyz, probs, probs.argmax(axis=1).astype(np.uint8), col, z


def test_a_half_found_column_is_labelled_mast_from_its_foot_to_under_its_top() -> None:
    xyz, probs, labels, col, z = _scene(0.9, 0.05)
    before = probs.copy()
    cfg = MastColumnConfig()
    out = complete_masts(xyz, probs, labels, cfg)
    want = col[(z > cfg.foot_margin) & (z < 8.0 - cfg.below_top)]
    assert (out[want] == MAST).all()
    assert (out[col[z > 4.0]] == MAST).all()  # the found half stays
    assert (out[: col[0]] == OTHER).all()  # the ground is no mast
    assert (out[col[z <= cfg.foot_margin]] == OTHER).all()
    assert np.array_equal(probs, before) and np.array_equal(labels, probs.argmax(axis=1))


def test_a_column_the_network_is_unsure_of_stays_as_it_was() -> None:
    # mean mast probability about (0.3 + 0.05) / 2 under the vote of 0.25 once its top is cut
    xyz, probs, labels, col, z = _scene(0.3, 0.05)
    out = complete_masts(xyz, probs, labels, MastColumnConfig(vote=0.4))
    assert np.array_equal(out, labels)


def test_points_of_no_mast_probability_and_disabled_runs_stay() -> None:
    xyz, probs, labels, col, z = _scene(0.9, 0.0)
    out = complete_masts(xyz, probs, labels, MastColumnConfig())
    assert (out[col[z < 4.0]] == OTHER).all()  # under min_probability
    off = complete_masts(*_scene(0.9, 0.05)[:3], MastColumnConfig(enabled=False))
    assert np.array_equal(off, _scene(0.9, 0.05)[2])


def test_rails_and_wires_in_a_column_keep_their_labels() -> None:
    xyz, probs, labels, col, z = _scene(0.9, 0.05)
    labels = labels.copy()
    labels[col[:10]] = RAIL
    labels[col[60:64]] = CONTACT_WIRE
    out = complete_masts(xyz, probs, labels, MastColumnConfig())
    assert (out[col[:10]] == RAIL).all() and (out[col[60:64]] == CONTACT_WIRE).all()


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**16),
    n=st.integers(0, 400),
    upper=st.floats(0, 1),
    lower=st.floats(0, 1),
)
def test_only_other_points_become_masts_and_none_is_lost(
    seed: int, n: int, upper: float, lower: float
) -> None:
    xyz, probs, labels, _, _ = _scene(upper, lower, seed)
    rng = np.random.default_rng(seed)
    extra = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(0, 9, n)])
    xyz = np.vstack([xyz, extra])
    p = rng.dirichlet(np.ones(NUM_CLASSES), n).astype(np.float32)
    probs = np.vstack([probs, p])
    labels = probs.argmax(axis=1).astype(np.uint8)
    out = complete_masts(xyz, probs, labels, MastColumnConfig())
    assert out.shape == labels.shape and out.dtype == labels.dtype
    changed = out != labels
    assert (labels[changed] == OTHER).all() and (out[changed] == MAST).all()
