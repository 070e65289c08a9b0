"""What --randomise widens for surveys the network must transfer to: materials' reflectance,
return numbering, trolley wires and system heights (synthetic/survey.py, synthetic/ohl.py)."""

from __future__ import annotations

import json

import laspy
import numpy as np
import pytest

from synthetic.als import generate_tiles
from synthetic.scene import SceneParams
from synthetic.survey import RETURN_CONVENTIONS, ALSParams

SMALL = {"survey": "fixed-wing", "ideal": True, "size": 40, "n_tracks": 1, "progress": False}
PLAIN = {"turnouts": 0, "parked_trains": 0, "overlap_prob": 0.0, "railway_bridge": False}


def _tile(tmp_path, name, scene=None, als=None):
    truth, _, js = generate_tiles(
        tmp_path / name,
        seed=3,
        scene_overrides={**PLAIN, "electrified": True, "tunnel_prob": 0.0, **(scene or {})},
        als_overrides=als,
        **SMALL,
    )
    return laspy.read(truth), json.loads(js.read_text())


def test_a_trolley_line_has_a_contact_wire_and_no_messenger(tmp_path):
    las, meta = _tile(tmp_path, "t", {"trolley": True})
    codes = np.asarray(las.classification)
    assert (codes == 14).sum() > 20 and (codes == 64).sum() == 0
    assert meta["scene"]["params"]["trolley"] is True
    assert all(s.get("trolley") for s in meta["scene"]["spans"])


def test_return_conventions(tmp_path):
    full, _ = _tile(tmp_path, "full")
    single, _ = _tile(tmp_path, "single", als={"returns": "single"})
    fl, _ = _tile(tmp_path, "fl", als={"returns": "first_last"})
    assert (np.asarray(full.number_of_returns) > 2).any()
    assert (np.asarray(single.return_number) == 1).all()
    assert (np.asarray(single.number_of_returns) == 1).all()
    assert len(single.points) == len(full.points)  # the same echoes, numbered otherwise
    assert np.asarray(fl.number_of_returns).max() <= 2 and len(fl.points) < len(full.points)


def test_material_gain_scales_intensity(tmp_path):
    base, _ = _tile(tmp_path, "b")
    dark, _ = _tile(tmp_path, "d", als={"material_gain": (0.5,) * 16})
    ratio = np.median(np.asarray(dark.intensity, float)) / np.median(np.asarray(base.intensity))
    assert 0.4 < ratio < 0.6


def test_randomise_draws_the_widened_ranges():
    rng = [np.random.default_rng(s) for s in range(300)]
    scenes = [SceneParams.draw(r, randomise=True) for r in rng]
    hs = np.array([s.system_height for s in scenes])
    assert hs.min() < 0.4 and hs.max() > 1.9
    assert 0.05 < np.mean([s.trolley for s in scenes]) < 0.3
    als = [ALSParams.draw(np.random.default_rng(s), randomise=True) for s in range(100)]
    assert {a.returns for a in als} == set(RETURN_CONVENTIONS)
    gains = np.array([a.material_gain for a in als])
    assert gains.min() < 0.55 and gains.max() > 1.8
    plain = ALSParams.draw(np.random.default_rng(0))
    assert plain.returns == "full" and plain.material_gain == ()


def test_an_unknown_return_convention_is_refused(tmp_path):
    with pytest.raises(ValueError, match="returns must be one of"):
        _tile(tmp_path, "x", als={"returns": "all"})


def test_a_tilted_look_puts_more_points_on_the_masts(tmp_path):
    def masts(name, tilt):
        las, meta = _tile(tmp_path, name, als={"density": 30.0, "look_tilt_deg": tilt})
        assert meta["als"]["look_tilt_deg"] == tilt
        return int((np.asarray(las.classification) == 15).sum()), len(las.points)

    (flat, n_flat), (tilted, n_tilted) = masts("flat", 0.0), masts("tilt", 20.0)
    assert tilted > 1.5 * flat  # the sides of the masts face the sensor
    assert abs(n_tilted - n_flat) < 0.1 * n_flat  # about the same density
    assert ALSParams.draw(np.random.default_rng(0)).look_tilt_deg == 0.0
    drawn = [ALSParams.draw(np.random.default_rng(s), randomise=True) for s in range(50)]
    assert (
        0.0
        <= min(a.look_tilt_deg for a in drawn)
        < 5.0
        < 15.0
        < max(a.look_tilt_deg for a in drawn)
    )


def test_the_command_line_sets_the_look_and_the_numbering(tmp_path, monkeypatch):
    from synthetic.cli import main

    calls = []
    monkeypatch.setattr("synthetic.tiles.generate_tiles", lambda *a, **k: calls.append(k) or [])
    for extra in ([], ["--look-tilt", "12.5", "--returns", "first_last"]):
        main(["als", str(tmp_path / "out"), "--no-progress", *extra])
    assert calls[0]["als_overrides"] is None  # drawn as before
    assert calls[1]["als_overrides"] == {"look_tilt_deg": 12.5, "returns": "first_last"}
