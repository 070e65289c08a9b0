"""Edge cases of the pole path after the scan network (review of 2026-12-16): verifier files
with bad numbers, an instance with no point near its axis, points that widening made mast in
instances too small to judge, and the confidence rule beside the verifier."""

from __future__ import annotations

import json

import numpy as np
import pytest

from railseg import classes
from railseg.errors import InputError
from railseg.scans.labels import drop_unsure_poles, group_instances, net_instances
from railseg.scans.pole_verify import MIN_POINTS, MODEL, instance_features, load_verifier

OTHER, MAST = classes.OTHER, classes.MAST


def _probs(idx: np.ndarray, mast: np.ndarray) -> np.ndarray:
    p = np.zeros((len(idx), classes.NUM_CLASSES), np.float32)
    p[:, MAST] = mast
    p[:, OTHER] = 1.0 - mast
    return p


@pytest.mark.parametrize(
    ("key", "value", "says"),
    [
        ("threshold", float("nan"), "threshold"),
        ("threshold", 5.0, "threshold"),
        ("scale", 0.0, "scale"),
        ("intercept", float("inf"), "finite"),
    ],  # fmt: skip
)
def test_a_verifier_with_bad_numbers_is_one_line(tmp_path, key, value, says) -> None:
    d = json.loads(MODEL.read_text())
    d[key] = [value] * len(d[key]) if isinstance(d[key], list) else value
    f = tmp_path / "v.json"
    f.write_text(json.dumps(d))
    with pytest.raises(InputError, match=says):
        load_verifier(f)


def test_a_hollow_instance_with_no_point_near_its_axis_gets_features() -> None:
    """A ring of radius 3 m (no point within 2 m of its centre) is judged, not a crash."""
    a = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    z = np.repeat(np.arange(0.0, 3.0, 0.5), len(a))
    ring = np.column_stack([20 + 3 * np.cos(np.tile(a, 6)), 3 * np.sin(np.tile(a, 6)), z])
    idx = np.full(len(ring), MAST, np.uint8)
    inst = np.ones(len(ring), np.uint32)
    ids, feats = instance_features(ring, idx, _probs(idx, np.full(len(ring), 0.9)), inst)
    assert list(ids) == [1]
    assert np.isfinite(feats).all()
    assert feats[0, 3] == pytest.approx(2.5)  # height above the instance's own lowest point


def test_points_widened_into_a_tiny_instance_go_back_to_other() -> None:
    """Five faint points (mast probability 0.3, network class other) far from anything form an
    instance of fewer than MIN_POINTS: they stay other, with no instance id."""
    faint = np.column_stack([np.full(5, 30.0), np.full(5, 8.0), np.arange(5) * 0.3])
    idx = np.full(5, OTHER, np.uint8)
    out_idx, out_inst = net_instances(faint, idx, _probs(idx, np.full(5, 0.3)),
                                      verifier=load_verifier())  # fmt: skip
    assert len(faint) < MIN_POINTS
    assert (out_idx == OTHER).all() and (out_inst == 0).all()


def test_a_tiny_instance_of_network_mast_points_is_no_pole_with_the_verifier() -> None:
    """Six points the network calls mast (0.9) far from anything: too few to judge, so with the
    verifier they take their other class and no id; without it they stay a mast instance."""
    few = np.column_stack([np.full(6, 30.0), np.full(6, 8.0), np.arange(6) * 0.3])
    idx = np.full(6, MAST, np.uint8)
    probs = _probs(idx, np.full(6, 0.9))
    out_idx, out_inst = net_instances(few, idx, probs, verifier=load_verifier())
    assert (out_idx == OTHER).all() and (out_inst == 0).all()
    plain_idx, plain_inst = net_instances(few, idx, probs)
    assert (plain_idx == MAST).all() and len(np.unique(plain_inst)) == 1 and plain_inst[0] > 0


def test_the_confidence_rule_counts_the_network_mast_points_only() -> None:
    """An instance of 20 confident mast points (0.95) and 30 widened ones (0.2): unsure by the
    mean of all (0.5), sure by the mean of the network's own mast points."""
    z = np.arange(50) * 0.1
    xyz = np.column_stack([np.full(50, 10.0), np.zeros(50), z])
    mast = np.where(np.arange(50) < 20, 0.95, 0.2)
    idx = np.full(50, MAST, np.uint8)
    probs = _probs(idx, mast)
    inst = group_instances(xyz, idx == MAST)
    all_idx, _ = drop_unsure_poles(idx, probs, inst, 0.8)
    own_idx, own_inst = drop_unsure_poles(idx, probs, inst, 0.8, counted=mast > 0.5)
    assert (all_idx != MAST).all()
    assert (own_idx == MAST).all() and (own_inst > 0).all()


def test_a_model_s_own_verifier_beside_it_is_the_one_used(tmp_path) -> None:
    from railseg.scans.pole_verify import verifier_for

    model = tmp_path / "adapted.onnx"
    assert verifier_for(model) is None  # nothing beside it: the shipped verifier
    assert verifier_for(None) is None
    (tmp_path / "adapted.verify.json").write_text("{}")
    assert verifier_for(model) == tmp_path / "adapted.verify.json"
    assert verifier_for(model, tmp_path / "mine.json") == tmp_path / "mine.json"  # settings win
