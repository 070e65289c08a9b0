"""A short synthetic trip: layout, labels against the drawn truth, GNSS, determinism, CLI."""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from railseg.classes import semantic_kitti_split
from synthetic.cli import main
from synthetic.lidar import LidarConfig
from synthetic.osm import LocalFrame
from synthetic.trip import generate_trip, prepare_world

OPTS = {"seed": 4, "duration": 1.5, "poles": "many", "channels": 32, "columns": 512,
        "deskewed": True}  # fmt: skip


@pytest.fixture(scope="module")
def trip(tmp_path_factory):
    return generate_trip(tmp_path_factory.mktemp("trip") / "a", progress=False, **OPTS)


def _scans(path):
    for k in range(len(list((path / "velodyne").glob("*.bin")))):
        pts = np.fromfile(path / "velodyne" / f"{k:06d}.bin", np.float32).reshape(-1, 4)
        lab = np.fromfile(path / "labels" / f"{k:06d}.label", np.uint32)
        yield pts, lab


def _poses(path):
    p = np.loadtxt(path / "poses.txt").reshape(-1, 3, 4)
    return np.concatenate([p, np.tile([[[0, 0, 0, 1.0]]], (len(p), 1, 1))], 1)


def _to_local(pts, pose):
    return pts[:, :3].astype(np.float64) @ pose[:3, :3].T + pose[:3, 3]


def test_layout(trip):
    meta = json.loads((trip / "trip.json").read_text())
    n = meta["counts"]["scans"]
    assert n == 15 == len(np.loadtxt(trip / "times.txt")) == len(_poses(trip))
    assert len(np.loadtxt(trip / "poses_tum.txt")) == n
    for pts, lab in _scans(trip):
        assert len(pts) == len(lab) > 1000
    frame = json.loads((trip / "frame.json").read_text())
    assert "25832" in frame["crs"] and len(frame["origin"]) == 3
    tum = np.loadtxt(trip / "poses_tum.txt")
    np.testing.assert_allclose(tum[:, 1:4], _poses(trip)[:, :3, 3], atol=1e-6)


def test_mast_points_at_truth_masts(trip):
    meta = json.loads((trip / "trip.json").read_text())
    legs: dict[int, list] = {}  # a portal's two legs share an instance; its beam joins them
    for m in meta["masts"]:
        legs.setdefault(m["instance"], []).append(m["xy"])
    seen = set()
    for (pts, lab), pose in zip(_scans(trip), _poses(trip), strict=True):
        sem, inst = semantic_kitti_split(lab)
        xy = _to_local(pts, pose)[:, :2]
        for i in np.unique(inst[sem == 15]):
            a, b = np.array(legs[i][0]), np.array(legs[i][-1])
            p = xy[(sem == 15) & (inst == i)]
            u = np.clip((p - a) @ (b - a) / max((b - a) @ (b - a), 1e-9), 0, 1)
            assert np.linalg.norm(a + u[:, None] * (b - a) - p, axis=1).max() < 0.5
            seen.add(int(i))
    assert len(seen) >= 3


def test_rail_points_on_rails(trip):
    cfg = LidarConfig(channels=OPTS["channels"], columns=OPTS["columns"])
    world = prepare_world(OPTS["seed"], OPTS["duration"], OPTS["poles"], cfg)
    tops = []
    for r in world.scene.rails:
        t, s = r["top"], np.linspace(0, len(r["top"]) - 1, 10 * len(r["top"]))
        tops.append(np.stack([np.interp(s, np.arange(len(t)), t[:, k]) for k in range(3)], 1))
    tops = np.concatenate(tops)
    tree = cKDTree(tops[:, :2])
    n = 0
    for (pts, lab), pose in zip(_scans(trip), _poses(trip), strict=True):
        rail = (lab & 0xFFFF) == 10
        p = _to_local(pts[rail], pose)
        d, i = tree.query(p[:, :2])
        assert (d < 0.14).all()  # foot half width (75 mm) + 3 sigma of noise on grazing rays
        dz = p[:, 2] - tops[i, 2]
        assert (dz > -0.25).all() and (dz < 0.06).all()
        n += rail.sum()
    assert n > 100


def test_gnss(trip):
    meta = json.loads((trip / "trip.json").read_text())
    g = np.loadtxt(trip / "gnss.csv", delimiter=",", skiprows=1, ndmin=2)
    rate = meta["gnss"]["rate_hz"]
    assert 1 <= rate <= 10 and len(g) == meta["gnss"]["n_fixes"] > 0
    np.testing.assert_allclose(g[:, 0] * rate, np.round(g[:, 0] * rate), atol=1e-6)
    f = json.loads((trip / "frame.json").read_text())
    frame = LocalFrame(f["crs"], tuple(f["origin"]))
    tum = np.loadtxt(trip / "poses_tum.txt")  # poses at sweep ends, from one period on
    g = g[(g[:, 0] >= tum[0, 0]) & (g[:, 0] <= tum[-1, 0])]
    xyz = frame.from_wgs84(g[:, 1], g[:, 2], g[:, 3])
    truth = np.stack([np.interp(g[:, 0], tum[:, 0], tum[:, k]) for k in (1, 2, 3)], 1)
    err = np.linalg.norm(xyz[:, :2] - truth[:, :2], axis=1)
    bound = 5 * (meta["gnss"]["sigma_m"] * 3 + meta["gnss"]["bias_sigma_m"]) + 0.01
    assert err.max() < bound and (g[:, 4] > 0).all()


def test_same_seed_same_bytes(trip, tmp_path):
    again = generate_trip(tmp_path / "b", progress=False, **OPTS)
    files = sorted(p.relative_to(trip) for p in trip.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    for f in files:
        assert (trip / f).read_bytes() == (again / f).read_bytes(), f


def test_cli_few_poles(tmp_path):
    argv = ["trip", str(tmp_path / "c"), "--seed", "2", "--duration", "0.3", "--poles", "few",
            "--channels", "8", "--columns", "64", "--gnss-rate-hz", "10", "--no-progress",
            "--motion-distortion", "--sensor", "generic"]  # fmt: skip
    assert main(argv) == 0
    meta = json.loads((tmp_path / "c" / "trip.json").read_text())
    assert meta["poles"] == "few" and meta["gnss"]["rate_hz"] == 10
    assert meta["lidar"]["motion_distortion"] and meta["counts"]["scans"] == 3
    assert meta["scene_overrides"]["electrified_fraction"] < 0.4


def test_gnss_outage_and_multipath():
    from synthetic.gnss import GnssConfig, simulate_gnss
    from synthetic.network import build_network
    from synthetic.route import Trajectory, draw_route, draw_speed_profile

    rng = np.random.default_rng(0)
    sp = draw_speed_profile(rng, 120.0, v_range_kmh=(60, 60))
    traj = Trajectory(draw_route(rng, build_network(rng, 2600.0), 2500.0), sp)
    cfg = GnssConfig(rate_hz=10, sigma_m=0.05, bias_sigma_m=0.05, p_dropout=0.0)
    fix = simulate_gnss(rng, traj, 120.0, cfg, outages=[(600, 620)], multipath=[(1000, 1300)])
    s = sp.distance(fix[:, 0])
    assert not ((s > 600 - cfg.outage_pad_m) & (s < 620 + cfg.outage_pad_m)).any()
    assert ((s > 560) & (s < 580)).any() and ((s > 640) & (s < 660)).any()
    err = np.linalg.norm(fix[:, 1:3] - traj.poses(fix[:, 0])[:, :2, 3], axis=1)
    mp, calm = (s > 1000) & (s < 1300), (s > 200) & (s < 500)
    assert err[mp].mean() > 5 * err[calm].mean()
    assert (fix[mp, 4] < err[mp]).mean() > 0.5  # multipath: the reported std is too optimistic


def test_gnss_outage_while_in_tunnel():
    from synthetic.gnss import GnssConfig, simulate_gnss
    from synthetic.trip_world import gnss_zones

    cfg = LidarConfig(channels=8, columns=64)
    world = prepare_world(5, 30.0, "many", cfg, tunnel=True)  # this route runs through it
    tun = world.scene.tunnel
    t = np.arange(0.0, 30.0, 0.1)
    inside = tun.contains(world.traj.poses(t)[:, :2, 3])
    assert inside.sum() >= 10
    outages, _ = gnss_zones(world)
    gcfg = GnssConfig(rate_hz=10, p_dropout=0.0)
    fix = simulate_gnss(np.random.default_rng(0), world.traj, 30.0, gcfg, *gnss_zones(world))
    assert len(fix) > 100
    assert not tun.contains(world.traj.poses(fix[:, 0])[:, :2, 3]).any()
    s = world.speed.distance(t[inside])
    assert any(a <= s.min() and s.max() <= b for a, b in outages)


def test_station_stop_at_the_platform_with_multipath():
    from synthetic.trip_world import gnss_zones

    world = prepare_world(0, 40.0, "many", LidarConfig(channels=8, columns=64))
    plat = world.scene.truth["platform"]
    assert world.stop_at_platform
    xy = world.scene.axes[plat["axis"]].xyz[(plat["v0"] + plat["v1"]) // 2, :2]
    stop = world.traj.poses(np.array([world.speed.stops[-1][0]]))[0, :2, 3]
    assert np.linalg.norm(stop - xy) < 25.0  # the train halts beside the platform
    s_stop = world.speed.stops[-1][2]
    assert any(a <= s_stop <= b for a, b in gnss_zones(world)[1])


def test_gauge_sets_the_roll_and_the_scene():
    world = prepare_world(3, 1.0, "many", LidarConfig(channels=8, columns=64), gauge=1.0)
    assert world.scene.truth["params"]["gauge"] == 1.0
    assert world.route.gauge == pytest.approx(1.065)  # cant base: gauge + 65 mm


def test_cli_randomise_is_reproducible_and_recorded(tmp_path):
    from synthetic.sensors import EGO_CODE, PRESETS, RANDOM_RANGES

    argv = ["--seed", "6", "--duration", "0.2", "--randomise", "--channels", "12", "--columns",
            "128", "--dual-returns", "--no-progress"]  # fmt: skip
    assert main(["trip", str(tmp_path / "a"), *argv]) == 0
    assert main(["trip", str(tmp_path / "b"), *argv]) == 0
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*.*"))
    for f in files:
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f
    meta = json.loads((tmp_path / "a" / "trip.json").read_text())
    lidar = meta["lidar"]
    assert meta["randomise"] and lidar["sensor"] in PRESETS and lidar["channels"] == 12
    assert lidar["columns"] == 128 and lidar["dual_returns"] and lidar["motion_distortion"]
    lo, hi = meta["v_range_kmh"]
    assert RANDOM_RANGES["v_min_kmh"][0] <= lo <= hi <= RANDOM_RANGES["v_max_kmh"][1]
    assert RANDOM_RANGES["height_m"][0] <= lidar["height_m"] <= RANDOM_RANGES["height_m"][1]
    codes = np.concatenate([lab & 0xFFFF for _, lab in _scans(tmp_path / "a")])
    assert (EGO_CODE in codes) == (lidar["ego"] == "label")
