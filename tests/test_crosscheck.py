"""The geometry behind --method auto's checks (railseg/crosscheck.py): the network's own tracks
excuse a track the teacher missed, and masts the network does not see are counted."""

from __future__ import annotations

import numpy as np

from railseg import agreement as ag
from railseg import classes
from railseg import crosscheck as cc
from railseg.classical.labels import to_probs
from railseg.classical.rails import detect_tracks
from railseg.classical.rails_config import RailsConfig

CFG = RailsConfig()
HALF = CFG.half_span


def _two_tracks(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Ballast, rail heads and contact wires of two straight tracks along y (axes x = 10 and
    x = 14.5), and bright ground patches at x = 25-30; (xyz, truth indices)."""
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(5, 32, 80_000), rng.uniform(0, 100, 80_000)
    lat = np.minimum(np.abs(x - 10.0), np.abs(x - 14.5))
    head = (np.abs(lat - HALF) < 0.036) & (x < 20)
    z = -0.2 + rng.normal(0, 0.015, len(x)) + np.where(head, 0.2, 0.0)
    wire_x = np.repeat([10.0, 14.5], [200, 400])  # the second wire scanned twice as densely
    wire_y = np.concatenate([np.linspace(0, 100, 200), np.linspace(0, 100, 400)])
    wire = np.column_stack([wire_x, wire_y, np.full(600, 5.5)])
    xyz = np.vstack([np.column_stack([x, y, z]), wire])
    truth = np.concatenate([np.where(head, classes.RAIL, classes.OTHER), np.full(600, 2)])
    return xyz, truth.astype(np.uint8)


def test_a_track_the_teacher_missed_is_excused_bright_ground_is_not():
    xyz, truth = _two_tracks()
    teacher = truth.copy()
    teacher[(xyz[:, 0] > 12.25)] = classes.OTHER  # the teacher found the track at x = 10 only
    teacher_tracks = detect_tracks(xyz[xyz[:, 0] < 12.25], CFG)
    assert len(teacher_tracks) == 1
    net = truth.copy()
    blobs = (xyz[:, 0] > 25) & (xyz[:, 0] < 30) & (xyz[:, 1] % 20 < 8)
    net[blobs] = classes.RAIL  # bright ground the network calls rail
    ok = cc.excused(xyz, net, teacher_tracks, CFG)
    second = xyz[:, 0] > 12.25
    assert ok[(truth == classes.RAIL) & second].mean() > 0.95  # its rails
    assert ok[(truth == 2) & second].all()  # its wires
    assert not ok[blobs].any()  # no gauge-paired lines in bright ground
    assert not ok[(truth == 2) & ~second].any()  # the teacher's own track is the teacher's
    probs = to_probs(teacher, np.ones(len(teacher), np.float32))
    without = ag.fallback_reasons(net, teacher, probs, 0.5)
    with_ = ag.fallback_reasons(net, teacher, probs, 0.5, ok)
    assert {"rail", "contact_wire"} <= set(without)
    assert "contact_wire" not in with_  # the missed track's wires are no spill
    net_only_tracks = truth.copy()
    assert ag.fallback_reasons(net_only_tracks, teacher, probs, 0.5, ok) == {}


def test_no_tracks_in_the_networks_rails_excuse_nothing():
    xyz, truth = _two_tracks()
    none = np.zeros(len(xyz), np.uint8)
    assert not cc.excused(xyz, none, [], CFG).any()
    assert cc.network_tracks(xyz, none, CFG) == []


def _masts(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``n`` mast columns of 60 points each, 50 m apart; (xyz, object id)."""
    xyz = np.concatenate(
        [
            np.column_stack(
                [rng.normal(50 * i, 0.1, 60), rng.normal(3.5, 0.1, 60), rng.uniform(0, 8, 60)]
            )
            for i in range(n)
        ]  # fmt: skip
    )
    return xyz, np.repeat(np.arange(n), 60)


def test_missed_masts_are_counted_and_fall_back():
    rng = np.random.default_rng(1)
    xyz, ids = _masts(6, rng)
    teacher = np.full(len(xyz), classes.MAST, np.uint8)
    net = teacher.copy()
    net[np.isin(ids, [0, 1, 2])] = classes.OTHER  # three masts unseen
    net[(ids == 3) & (rng.random(len(xyz)) < 0.5)] = classes.OTHER  # one half seen: not missed
    assert cc.missed_instances(xyz, net, teacher, classes.MAST) == (3, 6)
    assert len(np.unique(cc.objects(xyz[:, :2]))) == 6
    probs = to_probs(teacher, np.ones(len(teacher), np.float32))
    why = ag.fallback_reasons(net, teacher, probs, 0.5, missed={classes.MAST: (3, 6)})
    assert "misses 3 of the teacher's 6 masts" in why["mast"]
    one = ag.fallback_reasons(net, teacher, probs, 0.5, missed={classes.MAST: (1, 6)})
    assert "mast" not in one  # a single mast is no evidence (a pole the rules took for one)


def test_auto_completes_the_masts_the_network_sees_in_part_and_no_others():
    rng = np.random.default_rng(2)
    xyz, ids = _masts(4, rng)
    teacher = np.full(len(xyz), classes.MAST, np.uint8)
    net = teacher.copy()
    low = xyz[:, 2] < 3.0
    net[(ids == 0) & low] = classes.OTHER  # mast 0: its foot unseen
    net[ids == 1] = classes.OTHER  # mast 1: unseen (a pole the rules may have taken for a mast)
    net[(ids == 2) & low] = classes.CONTACT_WIRE  # mast 2: its foot called another class
    net_probs = to_probs(net, np.ones(len(net), np.float32))
    before = net_probs.copy()
    probs = to_probs(teacher, np.full(len(teacher), 0.9, np.float32))
    fill = cc.seen_in_part(xyz, net, teacher, classes.MAST)
    assert np.array_equal(fill, (ids == 0) & low)
    idx, out = ag.blend(net, net_probs, teacher, probs, [], fill)
    assert np.array_equal(idx[fill], teacher[fill]) and np.array_equal(idx[~fill], net[~fill])
    assert np.allclose(out[fill], probs[fill]) and np.array_equal(net_probs, before)
    idx, _ = ag.blend(net, net_probs, teacher, probs, ["mast"])
    assert np.array_equal(idx, teacher)


def test_masts_only_the_network_sees_follow_a_teacher_that_sees_this_surveys_masts():
    rng = np.random.default_rng(3)
    xyz, ids = _masts(6, rng)
    teacher = np.where(ids < 4, classes.MAST, classes.OTHER).astype(np.uint8)  # it sees 4
    net = np.full(len(xyz), classes.MAST, np.uint8)  # the network sees all 6
    none = np.zeros(len(xyz), bool)
    got = cc.unseen_by_teacher(xyz, net, teacher, classes.MAST, none)
    assert np.array_equal(got, ids >= 4)
    excuse = ids == 5  # beside a track the teacher missed: kept
    assert np.array_equal(cc.unseen_by_teacher(xyz, net, teacher, classes.MAST, excuse), ids == 4)
    few = np.where(ids < 2, classes.MAST, classes.OTHER).astype(np.uint8)  # it sees 2 of 6
    assert not cc.unseen_by_teacher(xyz, net, few, classes.MAST, none).any()
    probs = to_probs(teacher, np.ones(len(teacher), np.float32))
    why, also = cc.auto_checks(np.c_[xyz[:, :2], xyz[:, 2]], net, teacher, probs, [], 0.5, CFG)
    assert "mast" not in why and np.array_equal(also, ids >= 4)
    idx, _ = ag.blend(net, None, teacher, probs, sorted(why), also)
    assert np.array_equal(idx, teacher)
    # wires of the network's pass beside mast 5 where the teacher has none: mast 5 is kept
    pair, pair_t = _wires_along_x(240.0, 260.0, 0.5)
    xyz2 = np.vstack([xyz, pair])
    net2, teacher2 = np.concatenate([net, pair_t]), np.concatenate([teacher, 0 * pair_t])
    probs2 = to_probs(teacher2, np.ones(len(teacher2), np.float32))
    why, also = cc.auto_checks(xyz2, net2, teacher2, probs2, [], 0.5, CFG)
    assert np.array_equal(also[: len(xyz)], ids == 4) and not also[len(xyz) :].any()


def _wires_along_x(x0: float, x1: float, y: float) -> tuple[np.ndarray, np.ndarray]:
    """A contact wire at 5.5 m along x (y fixed) and its messenger 1.2 m above."""
    xyz, labels = _wires(x0, x1, y, True)
    return xyz[:, [1, 0, 2]], labels


def _wires(y0: float, y1: float, x: float, messenger: bool) -> tuple[np.ndarray, np.ndarray]:
    """A contact wire at 5.5 m along y (x fixed) and, with ``messenger``, its messenger 1.2 m
    above; (xyz, truth indices)."""
    y = np.linspace(y0, y1, int(4 * (y1 - y0)))
    cw = np.column_stack([np.full(len(y), x), y, np.full(len(y), 5.5)])
    if not messenger:
        return cw, np.full(len(y), classes.CONTACT_WIRE, np.uint8)
    cat = cw + [0.0, 0.1, 1.2]
    labels = np.repeat([classes.CONTACT_WIRE, classes.CATENARY_WIRE], len(y)).astype(np.uint8)
    return np.vstack([cw, cat]), labels


def test_a_wire_pair_where_the_teacher_has_no_wire_is_excused_a_lone_band_is_not():
    rng = np.random.default_rng(3)
    ground = np.column_stack(
        [rng.uniform(0, 60, 20_000), rng.uniform(0, 100, 20_000), np.zeros(20_000)]
    )
    main, main_t = _wires(0, 100, 10.0, True)  # the track the teacher follows
    branch, branch_t = _wires(0, 100, 20.0, True)  # a branch it does not
    band = np.column_stack([np.full(200, 40.0), np.linspace(0, 50, 200), np.full(200, 7.0)])
    xyz = np.vstack([ground, main, branch, band])
    net = np.concatenate(
        [
            np.zeros(20_000, np.uint8),
            main_t,
            branch_t,
            np.full(200, classes.CATENARY_WIRE, np.uint8),
        ]
    )
    teacher = net.copy()
    teacher[20_000 + len(main) :] = classes.OTHER  # silent on the branch and the band
    ok = cc.paired_wires(xyz, net, teacher)
    on_branch = np.zeros(len(xyz), bool)
    on_branch[20_000 + len(main) : 20_000 + len(main) + len(branch)] = True
    assert ok[on_branch].mean() > 0.95  # both wires of the branch
    assert not ok[-200:].any()  # a band with no contact wire below it
    assert not ok[20_000 : 20_000 + len(main)].any()  # where the teacher has wires, it speaks
    probs = to_probs(teacher, np.ones(len(teacher), np.float32))
    assert "catenary_wire" in ag.fallback_reasons(net, teacher, probs, 0.5)
    # the band alone (200 of 1,000 catenary points) is under the spill limit once the branch is
    assert "catenary_wire" not in ag.fallback_reasons(net, teacher, probs, 0.5, ok)
    lone, lone_t = _wires(0, 100, 30.0, False)  # a contact wire alone (a trolley wire)
    assert not cc.paired_wires(lone, lone_t, np.zeros(len(lone), np.uint8)).any()


def test_auto_takes_the_teachers_labels_where_the_network_is_unsure():
    rng = np.random.default_rng(4)
    xyz, ids = _masts(2, rng)
    teacher = np.where(ids == 0, classes.MAST, classes.OTHER).astype(np.uint8)
    net = np.full(len(xyz), classes.MAST, np.uint8)  # mast 1 too, but unsure of it
    p = np.where(ids == 0, 0.97, 0.6).astype(np.float32)
    net_probs = to_probs(net, p)
    assert np.array_equal(ag.unsure(net, net_probs, 0.9), ids == 1)
    assert not ag.unsure(net, net_probs, 0.0).any() and not ag.unsure(net, None, 0.9).any()
    other = np.zeros(len(xyz), np.uint8)  # an unsure "other" is the network's own
    assert not ag.unsure(other, to_probs(other, p), 0.9).any()
    probs = to_probs(teacher, np.ones(len(teacher), np.float32))
    _, also = cc.auto_checks(xyz, net, teacher, probs, [], 0.5, CFG, net_probs, 0.9)
    assert np.array_equal(also, ids == 1)
    idx, _ = ag.blend(net, net_probs, teacher, probs, [], also)
    assert np.array_equal(idx, teacher)
    _, kept = cc.auto_checks(xyz, net, teacher, probs, [], 0.5, CFG)  # without: kept
    assert not kept.any()
