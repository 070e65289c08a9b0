"""The ALS error model: blended rail echoes, the label rule, strip offsets, noise by incidence."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial import cKDTree

from synthetic import als_errors as err
from synthetic.survey import ALSParams
from synthetic.tiles import make_tile

SMALL = dict(size=60.0, density=30.0, n_tracks=2, survey="helicopter")
ON = dict(electrified=True, electrified_fraction=1.0, overbridge=False)


def _rail_dz(ideal: bool):
    pts, scene, meta = make_tile(11, 0, **SMALL, scene_overrides=ON, ideal=ideal)
    xyz = pts["xyz"] - np.asarray(meta["origin"])
    top = np.concatenate([r["top"] for r in scene.rails])
    tree = cKDTree(top[:, :2])
    d, i = tree.query(xyz[:, :2])
    near = d < 0.2  # the plan offsets of strips move points by 5-15 cm
    return xyz[near, 2] - top[i[near], 2], pts["classification"][near], meta


@pytest.fixture(scope="module")
def pair():
    return _rail_dz(True), _rail_dz(False)


def test_rail_edge_echoes_land_between_head_and_sleeper(pair):
    (dz0, c0, _), (dz1, c1, _) = pair
    band = lambda dz: (dz > -0.13) & (dz < -0.03)  # noqa: E731  between head and sleeper top
    ideal = band(dz0[c0 == 10]).mean()
    mixed = band(dz1[c1 == 10]).mean()
    assert ideal < 0.15 < mixed  # the ideal head and foot are resolved; blends fill the gap
    assert np.median(dz1[c1 == 10]) < np.median(dz0[c0 == 10]) - 0.02  # blends lower the head
    assert len(dz1[c1 == 10]) > 0.7 * len(dz0[c0 == 10])  # most rail echoes keep their label


def test_ambiguous_echoes_are_ignored_and_strip_errors_are_recorded(pair):
    (_, c0, _), (_, c1, meta) = pair
    assert (c1 == 0).sum() > (c0 == 0).sum()
    se = meta["als"]["strip_errors"]
    assert np.all(np.abs(se["dz"]) <= 0.05)
    plan = np.linalg.norm(se["dxy"], axis=1)
    assert np.all((plan >= 0.01 - 1e-9) & (plan <= 0.06 + 1e-9))  # helicopter: 1-6 cm
    assert np.all(np.abs(se["boresight_deg"]) <= 0.01)
    assert np.all(np.abs(np.asarray(se["gain"]) - 1) <= 0.15)


def _step_cast(z_left: float, z_right: float, z0: float):
    """Rays straight down from height z0 onto a step at x = 0: left code 10, right code 2."""

    def cast(buf):
        x = buf[:, 0].astype(float)
        left = x < 0
        t = z0 - np.where(left, z_left, z_right)
        nrm = np.tile([0.0, 0.0, 1.0], (len(buf), 1))
        return t, np.where(left, 0, 1), nrm

    return cast


MESH = SimpleNamespace(tri_code=np.array([10, 2], np.uint8),
                       tri_material=np.array([2, 1], np.uint8),  # rail, ballast
                       tri_instance=np.zeros(2, np.uint32))  # fmt: skip


def test_label_rule_energy_share():
    p = ALSParams(range_gate=0.6, mix_threshold=0.6)
    cast = _step_cast(0.17, 0.0, 100.0)
    x = np.linspace(-0.3, 0.3, 601)  # one pulse every mm across a rail-head edge at x = 0
    n = len(x)
    org = np.column_stack([x, np.zeros(n), np.full(n, 100.0)])
    d = np.tile([0.0, 0.0, -1.0], (n, 1))
    t0, pid, _ = cast(org)
    code0 = MESH.tri_code[pid]
    gain0 = np.where(pid == 0, 0.45, 0.18)
    rng = np.random.default_rng(0)
    inst0, fp, flight = np.zeros(n, np.uint32), np.full(n, 0.3), np.array([1.0, 0, 0])
    r, code, _, _ = err.mix_footprint(
        cast, org, d, t0, code0, inst0, gain0, fp, flight, MESH, 2, p, rng
    )
    z = 100.0 - r
    far = np.abs(x) > 0.1  # the footprint (ring radius 9 cm) on one surface: exact hit and code
    assert np.allclose(z[far], np.where(x[far] < 0, 0.17, 0.0)) and np.all(code[far] == code0[far])
    edge = np.abs(x) < 0.05  # a blend between the surfaces, labelled by the 60 % energy rule
    assert np.all((z[edge] > 0.0) & (z[edge] < 0.17))
    assert set(np.unique(code)) == {0, 2, 10}  # the bright rail dominates past its edge,
    assert np.all(x[code == 10] < 0.09) and np.all(x[code == 2] > 0.0)  # the dark ballast not
    assert np.all(x[code == 0] >= 0.0) and np.all(x[code == 0] < 0.09)


def test_range_noise_grows_with_incidence_and_darkness():
    p = ALSParams(range_noise=0.01)
    fp = np.full(3, 0.2)
    s = err.range_sigma(p, np.array([0.3, 0.3, 0.12]), np.array([1.0, 0.5, 1.0]), fp)
    assert s[0] == pytest.approx(0.01) and s[1] > 2 * s[0] and s[2] > 1.4 * s[0]


def test_strip_height_offsets_show_between_overlapping_strips():
    pts, _, meta = make_tile(3, 0, size=80.0, density=20.0, survey="fixed-wing",
                             als_overrides={"strip_dz": 0.05, "boresight_deg": 0.0})  # fmt: skip
    dz = np.asarray(meta["als"]["strip_errors"]["dz"])
    xyz, cls, src = pts["xyz"], pts["classification"], pts["point_source_id"].astype(int) - 1
    g = cls == 2
    cell = np.floor(xyz[g, :2] / 2.0).astype(int)
    strips = np.unique(src[g])
    assert len(strips) >= 2
    a, b = strips[:2]
    ca = {tuple(k): z for k, z in zip(cell[src[g] == a], xyz[g][src[g] == a, 2], strict=True)}
    diffs = [z - ca[tuple(k)] for k, z in zip(cell[src[g] == b], xyz[g][src[g] == b, 2],
                                              strict=True) if tuple(k) in ca]  # fmt: skip
    assert len(diffs) > 100
    assert np.median(diffs) == pytest.approx(dz[b] - dz[a], abs=0.03)


def test_fixed_wing_plan_offsets_are_5_to_15_cm():
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = ALSParams.draw(rng, survey="fixed-wing", randomise=True)
        plan = np.linalg.norm(err.draw_strip_errors(p, 4, rng)["dxy"], axis=1)
        assert np.all((plan >= 0.05 - 1e-9) & (plan <= 0.15 + 1e-9))
