"""Switches and crossings: the stations another rail runs between a track's own rails, and no
stagger exceedance there."""

from __future__ import annotations

import numpy as np
from ohl_corridor import straight_frame

from railseg.ohl.config import OhlConfig
from railseg.ohl.frames import SWITCH_PAD_M, switch_zone
from railseg.ohl.limits import exceedances
from railseg.ohl.wires import WireProfile


def _rails(x0: float, x1: float, y: float, step: float = 0.1) -> np.ndarray:
    x = np.arange(x0, x1, step)
    return np.column_stack([x, np.full(len(x), y), np.zeros(len(x))])


def test_a_rail_between_the_rails_makes_a_switch_zone():
    f = straight_frame(200)
    plain = np.vstack([_rails(0, 200, 0.7175), _rails(0, 200, -0.7175)])
    assert not switch_zone(f, plain).any()
    # a diverging rail crosses the track centre between x = 80 and 100
    x = np.arange(80, 100, 0.1)
    blade = np.column_stack([x, np.linspace(-0.45, 0.45, len(x)), np.zeros(len(x))])
    zone = switch_zone(f, np.vstack([plain, blade]))
    assert zone[80:100].all()
    pad = int(SWITCH_PAD_M)
    assert zone[80 - pad] and not zone[80 - pad - 2]
    assert zone[99 + pad] and not zone[99 + pad + 2]
    # a stray point or two between the rails is no switch
    assert not switch_zone(f, np.vstack([plain, [[50.0, 0.0, 0.0], [50.2, 0.1, 0.0]]])).any()


def test_no_stagger_exceedance_in_a_switch_zone():
    f = straight_frame(200)
    n = len(f)
    height = np.full(n, 5.5)
    stagger = np.zeros(n)
    stagger[30:40] = 0.6  # beyond the 0.40 m limit on plain track
    stagger[120:130] = 0.6  # and in the switch zone
    f.switch[110:140] = True
    w = WireProfile(height, stagger, np.full(n, 10))
    found, _ = exceedances([f], [w], [], [], [], OhlConfig())
    st = [e for e in found if e.kind == "stagger"]
    assert len(st) == 1 and 30 <= st[0].station < 40


def test_a_short_stretch_of_another_wire_is_not_measured():
    from railseg.ohl.config import MeasureConfig
    from railseg.ohl.wires import profile

    f = straight_frame(200)
    x = np.arange(0.0, 200.0, 0.25)
    left = 0.2 * np.sin(2 * np.pi * x / 120.0)  # the track's zig-zag
    foreign = (x > 100) & (x < 110)  # here only a crossing wire 0.7 m off was seen
    left[foreign] = -0.7 - 0.01 * (x[foreign] - 100)
    up = np.full(len(x), 5.5)
    w = profile(f, x, left, up, MeasureConfig())
    s = f.s
    assert not w.found[(s > 101) & (s < 109)].any()
    ok = w.found & ((s < 95) | (s > 115)) & (s > 5) & (s < 195)
    assert ok.sum() >= 160
    truth = 0.2 * np.sin(2 * np.pi * s / 120.0)
    assert np.abs(w.stagger[ok] - truth[ok]).max() < 0.02


def test_a_run_beyond_a_limit_bridges_a_short_gap():
    f = straight_frame(200)
    n = len(f)
    stagger = np.zeros(n)
    stagger[50:60] = 0.6
    stagger[54:56] = np.nan  # two metres the wire was not seen, inside the run
    stagger[80] = 0.6  # a lone metre is noise
    w = WireProfile(np.where(np.isfinite(stagger), 5.5, np.nan), stagger, np.full(n, 10))
    found, _ = exceedances([f], [w], [], [], [], OhlConfig())
    st = [e for e in found if e.kind == "stagger"]
    assert len(st) == 1 and st[0].extent_m == 10.0


def test_hardware_over_the_wire_at_a_support_is_not_the_wire():
    """A registration arm labelled as contact wire hangs 0.2-0.3 m over the wire within a metre
    of its support: the height there is the wire's, not lifted towards the arm's."""
    from railseg.ohl.config import MeasureConfig
    from railseg.ohl.wires import profile

    rng = np.random.default_rng(4)
    f = straight_frame(200)
    x = np.sort(rng.uniform(0.0, 200.0, 500))  # about 2.5 wire points a metre
    up = 5.5 + 0.01 * rng.standard_normal(len(x))
    arm_x = 100.0 + rng.uniform(-0.7, 0.7, 12)
    arm_up = 5.5 + rng.uniform(0.2, 0.3, 12)
    order = np.argsort(np.r_[x, arm_x], kind="stable")
    along, height = np.r_[x, arm_x][order], np.r_[up, arm_up][order]
    w = profile(f, along, np.zeros(len(along)), height, MeasureConfig())
    assert np.isfinite(w.height[96:105]).all()
    assert np.abs(w.height[96:105] - 5.5).max() < 0.01
