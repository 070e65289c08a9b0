"""The streaming Localizer: a replay is a loop over it, the same seed the same estimates, and
bad input a one-line RailsegError."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from loc_trips import hand_trip_config, make_trip

from railseg.errors import InputError, RailsegError
from railseg.localization.filterloop import trip_priors
from railseg.localization.localizer import Localizer, LocalizerEstimate
from railseg.localization.railmap import RailMap
from railseg.localization.replay import replay
from railseg.localization.trip_io import read_trip


@pytest.fixture(scope="module")
def trip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_trip(tmp_path_factory.mktemp("lz") / "trip", scans=10)


@pytest.fixture(scope="module")
def rmap(trip: Path) -> RailMap:
    return RailMap.for_trip(trip)


def _hand_loop(trip: Path, rmap: RailMap, seed: int, priors: bool) -> list[LocalizerEstimate]:
    """Every scan through Localizer.step, each fix passed at the first scan at or after it."""
    tr = read_trip(trip)
    g = tr.gnss
    kw = {}
    if priors:
        period, speed = trip_priors(tr.times, g.t, g.xy)
        kw = {"period": period, "start_speed": speed}
    out, fi = [], 0
    with Localizer(rmap, hand_trip_config(), seed=seed, landmarks="classical", **kw) as loc:
        for k, t in enumerate(tr.times):
            n = max(int(np.searchsorted(g.t, t, side="right")), 1 if k == 0 else 0)
            rows = np.column_stack([g.t, g.xy, g.std])[fi:n] if n > fi else None
            fi = max(fi, n)
            out.append(loc.step(tr.scan(k), t, gnss=rows))
    return out


def test_a_replay_is_a_loop_over_step(trip: Path, rmap: RailMap, tmp_path: Path) -> None:
    res = replay(
        trip, tmp_path, landmarks="classical", cfg=hand_trip_config(), seed=3, progress=False
    )
    ests = _hand_loop(trip, rmap, 3, priors=True)
    assert all(e.started for e in ests)
    np.testing.assert_array_equal(np.array([e.xy for e in ests]), res.xyz[:, :2])
    np.testing.assert_array_equal([e.heading for e in ests], res.heading)
    np.testing.assert_array_equal([e.spread_m for e in ests], res.spread)
    np.testing.assert_array_equal([e.mass for e in ests], res.mass)
    np.testing.assert_array_equal([e.degenerate for e in ests], res.degenerate)
    edges = [int(r.split(",")[3]) for r in (tmp_path / "confidence.csv").read_text().split()[1:]]
    assert [e.edge for e in ests] == edges
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert sum(e.poles for e in ests) == m["counts"]["detections"]


def test_same_seed_same_estimates_and_along_track(trip: Path, rmap: RailMap) -> None:
    a = _hand_loop(trip, rmap, 7, priors=False)
    b = _hand_loop(trip, rmap, 7, priors=False)
    assert [e.pose for e in a] == [e.pose for e in b]
    last = a[-1]
    assert last.edge == 0 and last.direction == 1  # track 0 (y = 0), driving towards +x
    length = float(rmap.length[last.edge])
    assert last.along_m == pytest.approx(last.frac * length)
    x0 = float(rmap.edges[0].xy[0, 0])
    assert last.along_m == pytest.approx(last.xy[0] - x0, abs=0.5)
    assert last.matrix()[:2, 3].tolist() == last.xy.tolist()
    assert np.isnan(last.z)  # the fixes carried no altitude


def test_before_the_first_fix_the_estimate_is_not_started(rmap: RailMap, trip: Path) -> None:
    scan = read_trip(trip).scan(0)
    with Localizer(rmap, hand_trip_config(), landmarks="classical") as loc:
        est = loc.step(scan, 0.1)
        assert not est.started and est.edge == -1 and np.isnan(est.xy).all()
        est = loc.step(scan[:, :3], 0.2, gnss=(0.15, 5.0, 0.1, 0.3, 41.0))  # (N, 3): intensity 0
        assert est.started and est.edge in (0, 1) and est.z == 41.0
        est = loc.step(scan, 0.3, gnss=[(0.25, 7.5, 0.0, 99.0)])  # too poor a fix: not used
        assert est.started


def _one_line(exc: pytest.ExceptionInfo) -> str:
    msg = str(exc.value)
    assert isinstance(exc.value, RailsegError) and "\n" not in msg and msg
    return msg


@pytest.mark.parametrize(
    ("scan", "t", "gnss", "words"),
    [
        (np.zeros((5, 2), np.float32), 1.0, None, "shape (5, 2)"),
        (np.zeros(12, np.float32), 1.0, None, "shape (12,)"),
        (np.array([[0.0, np.nan, 1.0, 0.0]]), 1.0, None, "NaN or infinite coordinates"),
        (np.array([["a", "b", "c"]]), 1.0, None, "not numbers"),
        (np.zeros((0, 4)), float("nan"), None, "NaN or infinite"),
        (np.zeros((0, 4)), "soon", None, "not a number"),
        (np.zeros((0, 4)), 1.0, (1.0, 2.0), "a fix is (t, x, y, std_m)"),
        (np.zeros((0, 4)), 1.0, [(1.0, 2.0, 3.0, np.nan)], "NaN or infinite t"),
        (np.zeros((0, 4)), 1.0, (1.0, 2.0, 3.0, -1.0), "std_m out of range"),
        (np.zeros((0, 4)), 1.0, [(1.0, 0, 0, 1), (0.5, 0, 0, 1)], "not strictly increasing"),
        (np.zeros((0, 4)), 1.0, "north", "not numbers"),
    ],
)
def test_bad_input_is_one_line(rmap: RailMap, scan, t, gnss, words: str) -> None:
    with Localizer(rmap, hand_trip_config(), landmarks="classical") as loc:
        with pytest.raises(InputError) as exc:
            loc.step(scan, t, gnss=gnss)
    assert words in _one_line(exc)


def test_times_must_increase_and_a_closed_localizer_refuses(rmap: RailMap) -> None:
    loc = Localizer(rmap, hand_trip_config(), landmarks="classical")
    loc.step(np.zeros((0, 4), np.float32), 1.0)
    with pytest.raises(InputError) as exc:
        loc.step(np.zeros((0, 4), np.float32), 1.0)
    assert "scan times not strictly increasing" in _one_line(exc)
    loc.step(np.zeros((0, 4), np.float32), 2.0, gnss=(1.5, 0.0, 0.0, 0.3))
    with pytest.raises(InputError) as exc:
        loc.step(np.zeros((0, 4), np.float32), 3.0, gnss=(1.5, 1.0, 0.0, 0.3))
    assert "GNSS times are not strictly increasing" in _one_line(exc)
    loc.close()
    with pytest.raises(RailsegError) as exc:
        loc.step(np.zeros((0, 4), np.float32), 4.0)
    assert "closed" in _one_line(exc)


def test_missing_map_or_frame_and_bad_arguments(trip: Path, rmap: RailMap, tmp_path: Path) -> None:
    cases = [
        ((tmp_path / "none.osm",), {"frame": trip / "frame.json"}, "map file not found"),
        ((trip / "map.osm",), {"frame": tmp_path / "frame.json"}, "frame file not found"),
        ((trip / "map.osm",), {}, "needs frame="),
        ((42,), {}, "map must be a RailMap"),
        ((rmap,), {"seed": -1}, "seed must be"),
        ((rmap,), {"period": 0.0}, "period must be > 0"),
        ((rmap,), {"start_speed": "fast"}, "start_speed must be a number"),
        ((rmap,), {"landmarks": "lidar"}, "--landmarks must be classical or net"),
        ((rmap, {"filter": 1}), {}, "config error at filter"),
        ((rmap,), {"landmarks": "net", "model": tmp_path / "no.onnx"}, "model file not found"),
    ]
    for args, kw, words in cases:
        with pytest.raises(RailsegError) as exc:
            Localizer(*args, **{"landmarks": "classical", **kw})
        assert words in _one_line(exc), (args, kw)


def test_a_map_path_with_its_frame_gives_the_same_map(trip: Path, rmap: RailMap) -> None:
    with Localizer(
        trip / "map.osm", hand_trip_config(), frame=trip / "frame.json", landmarks="classical"
    ) as a:
        assert len(a.map.edges) == len(rmap.edges)
        np.testing.assert_array_equal(a.map.poles, rmap.poles)


def test_the_whole_settings_as_config(trip: Path, rmap: RailMap, tmp_path: Path) -> None:
    """railseg.Settings, a dict or a YAML path give the Localizer their localization section
    (and classical.rails): the same estimates as that section given alone."""
    import railseg

    cfg = hand_trip_config()
    settings = railseg.Settings(localization=cfg)
    yaml_path = tmp_path / "s.yaml"
    yaml_path.write_text("localization:\n  odometry: {deskew: false}\n  filter: {particles: 200}\n")
    tr = read_trip(trip)
    rows = np.column_stack([tr.gnss.t, tr.gnss.xy, tr.gnss.std])
    got = []
    for config in (cfg, settings, settings.model_dump(), yaml_path):
        with railseg.Localizer(rmap, config, seed=1, landmarks="classical") as loc:
            got.append([loc.step(tr.scan(k), t, gnss=rows if k == 0 else None).xy
                        for k, t in enumerate(tr.times[:4])])  # fmt: skip
    for other in got[1:]:
        assert np.array_equal(np.asarray(other), np.asarray(got[0]))
    with pytest.raises(InputError, match="config file not found"):
        railseg.Localizer(rmap, tmp_path / "missing.yaml", landmarks="classical")


def test_one_fix_and_no_speed_given_takes_the_lidars(trip: Path, rmap: RailMap) -> None:
    """Started on a single fix with no start speed, the second scan's motion guess is the
    LiDAR's (as ``railseg replay --gnss first`` takes it); with a speed given, that speed."""
    from railseg.localization.replay_inputs import scan_speed

    tr = read_trip(trip)
    g = tr.gnss
    cfg = hand_trip_config()
    dt = tr.times[1] - tr.times[0]
    for given in (None, 3.0):
        seen: list = []
        with Localizer(rmap, cfg, landmarks="classical", start_speed=given) as loc:
            sense = loc.sensing.sense

            def record(pts, motion, gauge, seen=seen, sense=sense):
                seen.append(motion)
                return sense(pts, motion, gauge)

            loc.sensing.sense = record
            loc.step(tr.scan(0), tr.times[0], gnss=(g.t[0], *g.xy[0], g.std[0]))
            loc.step(tr.scan(1), tr.times[1])
        if given is None:
            v = scan_speed(tr.scan(0), tr.scan(1), cfg.odometry, dt)
            assert v > 20.0 and seen[1][0] == pytest.approx(v * dt)
        else:
            assert seen[1][0] == pytest.approx(3.0 * 0.1)  # the default period at the start
