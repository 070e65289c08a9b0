"""The visible-width estimate of pole instances (railseg.scans.pole_width) and its use by the
verifier: round posts and masts cast by a spinning sensor's rays at the origin."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railseg import classes
from railseg.scans.labels import net_instances
from railseg.scans.pole_verify import load_verifier
from railseg.scans.pole_width import (
    MIN_VISIBLE_WIDTH_M,
    WidthBounds,
    too_thin,
    visible_width,
)

STEP = np.radians(0.18)  # a 2048-column unit


def seen_column(x: float, y: float, radius: float, step: float = STEP) -> np.ndarray:
    """The points a sensor at the origin sees of an upright round column (axis x, y) from
    -4 to +3 m: each azimuth ray that meets it, at elevations every 0.2 m of height."""
    d = np.hypot(x, y)
    half = np.arcsin(min(radius / d, 1.0))
    centre = np.arctan2(y, x)
    az = np.arange(np.ceil((centre - half) / step), np.floor((centre + half) / step) + 1) * step
    u = np.column_stack([np.cos(az), np.sin(az)])
    b = u @ np.array([x, y])
    t = b - np.sqrt(np.maximum(b**2 - (d**2 - radius**2), 0.0))  # the near side of the circle
    z = np.arange(-4.0, 3.0, 0.2)
    xy = np.repeat(u * t[:, None], len(z), axis=0)
    return np.column_stack([xy, np.tile(z, len(az))])


@pytest.mark.parametrize("rng", [6.0, 10.0, 14.0])  # two or more rays on the post
def test_a_thin_post_is_estimated_below_the_least_width_and_a_mast_above(rng: float) -> None:
    post, mast = seen_column(rng, 3.0, 0.05), seen_column(rng, -3.0, 0.18)
    bound = visible_width(np.vstack([post, mast]), [np.arange(len(post)),
                                len(post) + np.arange(len(mast))])  # fmt: skip
    assert bound[0] < MIN_VISIBLE_WIDTH_M < bound[1]
    assert bound[1] >= 0.9 * 0.36 - STEP * rng  # the 5-95 % extent of the hits plus a gap


def test_one_azimuth_column_is_not_judged() -> None:
    post = seen_column(60.0, 0.0, 0.04)
    assert len(np.unique(np.round(np.arctan2(post[:, 1], post[:, 0]), 5))) == 1
    assert visible_width(post, [np.arange(len(post))])[0] == np.inf
    assert not too_thin(post, [np.arange(len(post))], MIN_VISIBLE_WIDTH_M)[0]


def test_the_bound_is_off_at_zero() -> None:
    post = seen_column(10.0, 2.0, 0.04)
    assert too_thin(post, [np.arange(len(post))], MIN_VISIBLE_WIDTH_M)[0]
    assert not too_thin(post, [np.arange(len(post))], 0.0)[0]


@settings(max_examples=60, deadline=None)
@given(
    azimuth=st.floats(-np.pi, np.pi),
    rng=st.floats(6.0, 40.0),
    radius=st.floats(0.1, 0.3),
)
def test_the_estimate_is_the_same_behind_the_sensor_and_within_a_ray_gap_of_the_width(
    azimuth: float, rng: float, radius: float
) -> None:
    """Behind the sensor (across +-pi) as in front, and within one ray's gap of the column's
    diameter: its edges lie up to a gap beyond its outermost hits."""
    pts = seen_column(rng * np.cos(azimuth), rng * np.sin(azimuth), radius)
    back = seen_column(-rng * np.cos(azimuth), -rng * np.sin(azimuth), radius)  # 1000 rays on
    est, est_back = (visible_width(p, [np.arange(len(p))])[0] for p in (pts, back))
    assert est == pytest.approx(est_back, abs=1e-6)
    if np.isfinite(est):
        gap = rng * STEP
        assert 0.85 * 2 * radius - gap <= est <= 2 * radius + gap + 1e-6  # 5-95 % of the hits


def _track_scene(poles: list[np.ndarray]):
    """Ground, two rails, a contact wire and a messenger (sensor frame, as the synthetic trips:
    rails at -3.9 m) and ``poles``, with the network's labels: every pole point mast at 0.9."""
    gx, gy = np.meshgrid(np.arange(0, 40, 0.5), np.arange(-12, 12, 0.5))
    ground = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, -4.1)])
    x = np.arange(0, 40, 0.1)
    line = lambda y, z: np.column_stack([x, np.full_like(x, y), np.full_like(x, z)])  # noqa: E731
    rails = np.vstack([line(-0.72, -3.9), line(0.72, -3.9)])
    parts = [(ground, classes.OTHER), (rails, classes.RAIL), (line(0.2, 1.7), classes.CONTACT_WIRE)]
    parts += [(line(0.2, 3.0), classes.CATENARY_WIRE)] + [(p, classes.MAST) for p in poles]
    xyz = np.vstack([p for p, _ in parts])
    idx = np.concatenate([np.full(len(p), c, np.uint8) for p, c in parts])
    probs = np.full((len(xyz), classes.NUM_CLASSES), 0.02, np.float32)
    probs[np.arange(len(xyz)), idx] = np.where(idx == classes.MAST, 0.9, 0.98)
    return xyz, idx, probs


def test_the_verifier_gives_a_thin_post_back_that_it_would_keep() -> None:
    """A mast and a post beside the track, both network pole instances that the verifier alone
    keeps; with the width estimate the post's points take their next class."""
    mast, post = seen_column(12.0, 3.2, 0.2), seen_column(14.0, -3.2, 0.05)
    xyz, idx, probs = _track_scene([mast, post])
    is_mast, is_post = np.zeros(len(xyz), bool), np.zeros(len(xyz), bool)
    is_mast[-len(mast) - len(post) : -len(post)], is_post[-len(post) :] = True, True
    v = load_verifier()
    keep_idx, keep_inst = net_instances(
        xyz, idx, probs, verifier=v, widths=WidthBounds(least_m=0.0)
    )
    out_idx, out_inst = net_instances(xyz, idx, probs, verifier=v)
    assert (keep_idx[is_post] == classes.MAST).all() and (keep_inst[is_post] > 0).all()
    assert (out_idx[is_post] != classes.MAST).all() and (out_inst[is_post] == 0).all()
    assert (out_idx[is_mast] == classes.MAST).all() and (out_inst[is_mast] > 0).all()
    assert (idx[is_post] == classes.MAST).all()  # the inputs are left as they were


def test_an_instance_reaching_past_the_bound_is_no_pole_and_a_portal_is() -> None:
    """With the verifier accepting everything, only the bounds act: an 80 m station roof on a
    column (reaching 20 m and more from its trunk) is given back; a column with a 12 m beam
    (a portal's leg and beam before the merge) and the mast stay."""
    from dataclasses import replace

    mast = seen_column(12.0, 3.2, 0.2)
    x = np.arange(0.0, 80.0, 0.25)
    roof = np.column_stack([np.repeat(x, 4), np.tile([-8.0, -7.8, -7.6, -7.4], len(x)),
                            np.full(4 * len(x), 2.5)])  # fmt: skip
    station = np.vstack([seen_column(40.0, -7.5, 0.2), roof])
    beam = np.column_stack([np.full(49, 30.0), np.linspace(3.2, 15.2, 49), np.full(49, 2.9)])
    portal = np.vstack([seen_column(30.0, 3.2, 0.2), beam])
    xyz, idx, probs = _track_scene([mast, station, portal])
    v = replace(load_verifier(), threshold=0.0)
    out_idx, _ = net_instances(xyz, idx, probs, verifier=v)
    n_m, n_s, n_p = len(mast), len(station), len(portal)
    at = np.cumsum([len(xyz) - n_m - n_s - n_p, n_m, n_s, n_p])
    assert (out_idx[at[0] : at[1]] == classes.MAST).all()
    assert (out_idx[at[1] : at[2]] != classes.MAST).all()
    assert (out_idx[at[2] : at[3]] == classes.MAST).all()
    kept, _ = net_instances(xyz, idx, probs, verifier=v, widths=WidthBounds(reach_m=np.inf))
    assert (kept[at[1] : at[2]] == classes.MAST).all()
