"""The network against the classical teacher: the agreement, the auto blend, and the runs that
print and store them (railseg/agreement.py, railseg segment --method auto|net)."""

from __future__ import annotations

import json

import laspy
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railseg import agreement as ag
from railseg import classes
from railseg.classical.labels import to_probs
from railseg.cli import main

K = classes.NUM_CLASSES


def _teacher(idx: np.ndarray, conf: float = 0.9) -> np.ndarray:
    return to_probs(idx.astype(np.uint8), np.full(len(idx), conf, np.float32))


def test_agreement_is_the_iou_over_the_teachers_confident_points():
    teacher = np.array([0] * 100 + [1] * 100 + [2] * 100, np.uint8)
    net = teacher.copy()
    net[100:150] = 0  # half the rail missed
    probs = _teacher(teacher)
    probs[250:300] = _teacher(teacher[250:300], 0.3)  # unsure contact-wire points: not counted
    net[250:300] = 4  # ... whatever the network says there
    got = ag.agreement(net, teacher, probs, 0.5)
    assert got["rail"] == pytest.approx(0.5)
    assert got["contact_wire"] == pytest.approx(1.0)
    assert got["catenary_wire"] is None and got["mast"] is None  # nothing to compare


def test_auto_falls_back_on_evidence_that_the_network_is_wrong():
    rng = np.random.default_rng(0)
    teacher = np.zeros(2000, np.uint8)
    teacher[:200], teacher[200:300], teacher[300:400] = classes.RAIL, classes.CONTACT_WIRE, 4
    probs = _teacher(teacher)
    good = teacher.copy()
    good[rng.choice(2000, 40, replace=False)] = 0
    assert ag.fallback_reasons(good, teacher, probs, 0.5) == {}
    missed = teacher.copy()
    missed[:180] = classes.OTHER  # 10 % of the teacher's rail
    assert list(ag.fallback_reasons(missed, teacher, probs, 0.5)) == ["rail"]
    confused = teacher.copy()
    confused[200:300] = classes.MAST  # contact wire called mast
    assert set(ag.fallback_reasons(confused, teacher, probs, 0.5)) == {"contact_wire", "mast"}
    spilled = teacher.copy()
    spilled[400:1200] = classes.RAIL  # ballast called rail: 80 % of its rail is "other"
    why = ag.fallback_reasons(spilled, teacher, probs, 0.5)
    assert list(why) == ["rail"] and "sure of other" in why["rail"]
    silent = np.zeros(2000, np.uint8)  # a teacher that finds nothing never overrules
    assert ag.fallback_reasons(spilled, silent, _teacher(silent), 0.5) == {}
    assert ag.teacher_silent(silent) and not ag.teacher_silent(teacher)
    idx, _ = ag.blend(confused, None, teacher, probs, ["contact_wire", "mast"])
    assert np.array_equal(idx, teacher)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.integers(0, K - 1), min_size=1, max_size=300),
    st.lists(st.integers(0, K - 1), min_size=300, max_size=300),
    st.sets(st.sampled_from([classes.NAMES[k] for k in classes.RAILWAY_INDICES])),
)
def test_blend_takes_the_teacher_exactly_on_the_fallback_classes(net_l, teach_l, fallback):
    net = np.array(net_l, np.uint8)
    teacher = np.array(teach_l[: len(net)], np.uint8)
    tp = _teacher(teacher)
    rng = np.random.default_rng(len(net))
    np_ = rng.random((len(net), K)).astype(np.float32)
    idx, probs = ag.blend(net, np_, teacher, tp, sorted(fallback))
    ks = [classes.NAMES.index(n) for n in fallback]
    take = np.isin(net, ks) | np.isin(teacher, ks)
    assert len(idx) == len(net)  # no point dropped or moved
    assert np.array_equal(idx[take], teacher[take]) and np.array_equal(idx[~take], net[~take])
    assert np.array_equal(probs[take], tp[take]) and np.array_equal(probs[~take], np_[~take])


def _run(tmp_path, small_tile, method, *extra):
    src = tmp_path / "in"
    src.mkdir(exist_ok=True)
    (src / "a.laz").write_bytes(small_tile["input"].read_bytes())
    (src / "b.laz").write_bytes(small_tile["input"].read_bytes())
    out = tmp_path / f"out_{method}"
    main(["segment", str(src), str(out), "--method", method, "--no-progress", *extra])
    return out


def test_auto_with_a_model_that_disagrees_gives_the_teachers_labels(tmp_path, small_tile, capsys):
    """A network that knows nothing (the tiny test model) agrees with the rules on no class:
    auto then writes exactly what the classical method writes, and says so per tile."""
    from netmodels import tiny_onnx

    model = str(tiny_onnx()[0])
    auto = _run(tmp_path, small_tile, "auto", "--model", model)
    err = capsys.readouterr().err
    assert err.count("the teacher's labels taken") == 2
    assert "network vs classical teacher" in err
    classical = _run(tmp_path, small_tile, "classical")
    for name in ("a.laz", "b.laz"):
        a, c = laspy.read(auto / name), laspy.read(classical / name)
        assert np.array_equal(a.classification, c.classification)
    manifest = json.loads((auto / ".railseg-manifest.json").read_text())
    entry = next(iter(manifest["tiles"].values()))
    assert set(entry["agreement"]) == {classes.NAMES[k] for k in classes.RAILWAY_INDICES}
    assert entry["fallback"]  # stored with the output
    net = laspy.read(_run(tmp_path, small_tile, "net", "--model", model) / "a.laz")
    a = laspy.read(auto / "a.laz")
    changed = np.count_nonzero(a.classification != net.classification) / len(a.points)
    assert entry["from_rules"] >= changed > 0  # the share of points auto took from the rules
    table = err[err.index("network vs classical teacher") :]
    assert f"{100 * entry['from_rules']:.1f} %" in table  # and printed per tile


def test_net_keeps_its_own_labels_and_warns(tmp_path, small_tile, capsys):
    from netmodels import tiny_onnx

    out = _run(tmp_path, small_tile, "net", "--model", str(tiny_onnx()[0]))
    err = capsys.readouterr().err
    assert "--method auto takes the rules' here" in err
    manifest = json.loads((out / ".railseg-manifest.json").read_text())
    assert all(e["fallback"] == [] for e in manifest["tiles"].values())
    assert all(e["from_rules"] is None for e in manifest["tiles"].values())
    assert " %" not in err[err.index("network vs classical teacher") :]
