"""Voxel tables against a brute-force neighbour search, and the input features."""

from __future__ import annotations

import numpy as np
import pytest
from netmodels import cloud

from railseg.errors import RailsegError
from railseg.features import eigen_features
from railseg.net.inputs import FEATURES, point_features, shape_features
from railseg.net.voxels import OFFSETS, build_tables, input_names

SIZES = (0.4, 1.2, 3.6)


def _brute(xyz: np.ndarray, s: int) -> tuple[dict, np.ndarray]:
    c = np.floor(xyz.astype(np.float64) / SIZES[0]).astype(np.int64) // 3**s
    keys = sorted({tuple(r) for r in c})
    return {k: i for i, k in enumerate(keys)}, c


@pytest.mark.parametrize("seed", [0, 1])
def test_tables_match_a_brute_force_search(seed):
    xyz = cloud(400, seed=seed)
    t = build_tables(xyz, SIZES, max_per_voxel=3)
    n = len(xyz)
    for s in range(len(SIZES)):
        ids, c = _brute(xyz, s)
        assert len(ids) == t.num_voxels[s]
        vox = np.array([ids[tuple(r)] for r in c])
        assert (t.p2v[s] == vox).all()  # ids follow sorted voxel coordinates
        keys = list(ids)
        want = np.array([[ids.get(tuple(np.add(k, o)), len(ids)) for o in OFFSETS] for k in keys])
        assert (t.nbr[s] == want).all()
        if s == 0:
            for v in range(len(ids)):
                members = np.flatnonzero(vox == v)[:3]
                row = t.members[v]
                assert (row[: len(members)] == members).all() and (row[len(members) :] == n).all()
        else:
            child_ids, _ = _brute(xyz, s - 1)
            parent = {ck: ids[tuple(np.floor_divide(ck, 3))] for ck in child_ids}
            assert (t.parent[s - 1] == np.array(list(parent.values()))).all()
            for v in range(len(ids)):
                kids = [child_ids[ck] for ck, p in parent.items() if p == v]
                row = t.children[s - 1][v]
                assert sorted(row[row < len(child_ids)]) == sorted(kids)


def test_inputs_follow_the_names_and_skip_unconvolved_neighbours():
    xyz = cloud(200)
    t = build_tables(xyz, SIZES, 4, conv_scales=(False, True, True))
    arrays = t.as_inputs()
    assert list(arrays) == input_names(3, (False, True, True))
    assert "nbr_0" not in arrays and arrays["nbr_1"].shape[1] == 27
    assert arrays["children_1"].shape[1] == 27
    assert all(a.dtype == np.int64 for a in arrays.values())


def test_tables_are_deterministic_and_refuse_bad_input():
    xyz = cloud(300)
    a, b = build_tables(xyz, SIZES, 4).as_inputs(), build_tables(xyz.copy(), SIZES, 4).as_inputs()
    assert all((a[k] == b[k]).all() for k in a)
    with pytest.raises(RailsegError):
        build_tables(np.zeros((0, 3), np.float32), SIZES, 4)
    with pytest.raises(ValueError, match="integer ratios"):
        build_tables(xyz, (0.4, 1.0), 4)


def test_point_features_shape_range_and_empty():
    xyz = cloud(500)
    f = point_features(xyz, np.full(500, 30000, np.uint16), np.ones(500), np.full(500, 2))
    assert f.shape == (500, len(FEATURES)) and f.dtype == np.float32
    assert np.isfinite(f).all()
    col = {name: f[:, i] for i, name in enumerate(FEATURES)}
    assert np.allclose(col["intensity"], 30000 / 65535)
    assert (col["return_number"] == 0).all() and np.allclose(col["number_of_returns"], 2 / 7)
    assert 0.0 <= col["verticality"].min() and col["verticality"].max() <= 1.0
    assert (point_features(xyz)[:, 3:6] == 0).all()
    assert point_features(np.zeros((0, 3), np.float32)).shape == (0, len(FEATURES))


def test_closed_form_shape_features_match_eigh():
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(300, 6, 3)) * [3.0, 1.0, 0.2]
    cov = np.einsum("gki,gkj->gij", pts, pts)
    cov[:3] = np.outer([0, 0, 1.0], [0, 0, 1.0])  # a vertical line
    cov[3:6] = np.eye(3)  # isotropic
    e = eigen_features(cov)
    want = np.column_stack([e[k] for k in ("linearity", "planarity", "scattering", "verticality")])
    got = shape_features(cov)
    np.testing.assert_allclose(got[6:], want[6:], atol=1e-9)
    np.testing.assert_allclose(got[:3], [[1, 0, 0, 1]] * 3, atol=1e-6)
    np.testing.assert_allclose(got[3:6, :3], [[0, 0, 1]] * 3, atol=1e-9)


def test_features_memory_follows_points_not_area():
    """Two clusters 100 km apart: sparse cells only (a dense grid would need ~10^10 cells)."""
    xyz = np.concatenate([cloud(200), cloud(200) + np.float32([100_000, 100_000, 0])])
    f = point_features(xyz)
    assert np.isfinite(f).all()
