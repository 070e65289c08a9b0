"""The network: shapes, seeded weights, presets, no scatter in forward, gradients flow."""

from __future__ import annotations

import ast
import inspect

import numpy as np
import pytest
import torch
from netmodels import TINY, cloud

from railseg.classes import NUM_CLASSES
from railseg.net import layers, model
from railseg.net.inputs import FEATURES, point_features
from railseg.net.model import PRESETS, NetConfig, build_model, count_parameters, model_tables


def _run(net: model.PointVoxelNet, xyz: np.ndarray) -> torch.Tensor:
    tabs = {k: torch.from_numpy(v) for k, v in model_tables(net.cfg, xyz).items()}
    return net(torch.from_numpy(point_features(xyz)), **tabs)


def test_same_seed_same_weights_whatever_the_global_rng():
    torch.manual_seed(1)
    a = build_model(TINY).state_dict()
    torch.manual_seed(2)
    b = build_model(TINY).state_dict()
    c = build_model(TINY.model_copy(update={"seed": TINY.seed + 1})).state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert any(not torch.equal(a[k], c[k]) for k in a if a[k].is_floating_point())


def test_logits_shape_and_gradients():
    torch.set_num_threads(1)
    net = build_model(TINY).train()
    out = _run(net, cloud(400))
    assert out.shape == (400, NUM_CLASSES)
    out.logsumexp(1).mean().backward()
    assert all(p.grad is not None for p in net.parameters())


def test_presets_are_small_and_consistent():
    for name, cfg in PRESETS.items():
        assert cfg.preset == name and cfg.num_features == len(FEATURES)
        n = count_parameters(build_model(cfg))
        assert 50_000 <= n <= 300_000, (name, n)


def test_config_refuses_what_would_break_the_tables():
    with pytest.raises(ValueError):
        NetConfig(voxel_sizes=(0.2, 0.5))  # not an integer ratio
    with pytest.raises(ValueError):
        NetConfig(voxel_sizes=(0.2, 0.6), widths=(8,), blocks=(0, 1))
    with pytest.raises(ValueError):
        NetConfig(num_classes=NUM_CLASSES + 1)


def test_forward_has_no_scatter():
    """No scatter-like call in the network code (the exported graph is checked too)."""
    names = set()
    for mod in (layers, model):
        for node in ast.walk(ast.parse(inspect.getsource(mod))):
            if isinstance(node, ast.Attribute):
                names.add(node.attr)
            elif isinstance(node, ast.Name):
                names.add(node.id)
    bad = {
        n for n in names if any(b in n for b in ("scatter", "index_add", "index_put", "index_copy"))
    }
    assert not bad, bad
