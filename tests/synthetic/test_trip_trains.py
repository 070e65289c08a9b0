"""Trains in a trip: a passing train seen with its motion, parked trains, determinism."""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation, Slerp

from railseg.classes import semantic_kitti_split
from synthetic.lidar_scene import LidarScene
from synthetic.limits import SettingError
from synthetic.sensor_config import lidar_config
from synthetic.trip import generate_trip, prepare_world

# seed 1: an oncoming passenger train on track A (110 km/h) and a parked one on the branch C
OPTS = {"seed": 1, "duration": 2.0, "poles": "many", "sensor": "os1-64", "channels": 32,
        "columns": 512, "trains": "both"}  # fmt: skip


@pytest.fixture(scope="module")
def trip(tmp_path_factory):
    return generate_trip(tmp_path_factory.mktemp("trains") / "a", progress=False, **OPTS)


@pytest.fixture(scope="module")
def axes():
    cfg, _ = lidar_config(np.random.default_rng(0), "os1-64", channels=32, columns=512)
    world = prepare_world(OPTS["seed"], OPTS["duration"], OPTS["poles"], cfg)
    return {a.name: a for a in world.scene.axes}


def _scans(path, meta):
    """Per scan (k >= 1): points in the local frame, each moved with the pose of its column's
    time (poses interpolated between sweep ends), the column times and the labels."""
    p = np.loadtxt(path / "poses.txt").reshape(-1, 3, 4)
    times = np.loadtxt(path / "times.txt")
    slerp = Slerp(times, Rotation.from_matrix(p[:, :, :3]))
    n, period = meta["lidar"]["columns"], 1.0 / meta["lidar"]["rate_hz"]
    for k in range(1, len(times)):
        pts = np.fromfile(path / "velodyne" / f"{k:06d}.bin", np.float32).reshape(-1, 4)
        lab = np.fromfile(path / "labels" / f"{k:06d}.label", np.uint32)
        az = np.arctan2(pts[:, 1], pts[:, 0])
        j = np.floor((np.pi - az) * n / (2 * np.pi)).astype(int) % n  # column of each point
        t = times[k] - period + j / n * period
        pos = np.stack([np.interp(t, times, p[:, k_, 3]) for k_ in range(3)], 1)
        local = slerp(t).apply(pts[:, :3].astype(np.float64)) + pos
        yield k, local, t, lab


def _arc(ax, xyz):
    """Arc length along ``ax`` of the foot of each point, and its distance in plan."""
    d, v = cKDTree(ax.xyz[:, :2]).query(xyz[:, :2])
    v = np.clip(v, 0, len(ax.s) - 2)
    tan = ax.xyz[v + 1, :2] - ax.xyz[v, :2]
    seg = np.linalg.norm(tan, axis=1)
    along = np.einsum("ij,ij->i", xyz[:, :2] - ax.xyz[v, :2], tan) / seg
    return ax.s[v] + along, d


def test_passing_train_moves_with_its_speed(trip, axes):
    meta = json.loads((trip / "trip.json").read_text())
    (rec,) = meta["trains"]["passing"]
    assert 80 <= rec["speed_kmh"] <= 160 and rec["oncoming"]
    ax, cars, ln = axes[rec["axis"]], rec["cars"], rec["car_length_m"]
    length = cars * ln + 0.8 * (cars - 1)
    times = np.loadtxt(trip / "times.txt")
    seen, in_gaps = 0, {"column": 0, "sweep end": 0}

    def rel(s, t):  # arc from the train's lower end at time t
        return s - rec["arc_at_meet_m"] - rec["arc_rate_m_s"] * (t - rec["t_meet_s"])

    for k, xyz, t, lab in _scans(trip, meta):
        sem, inst = semantic_kitti_split(lab)
        sel = (sem == 69) & (inst == rec["instance"])
        if sel.sum() < 50:
            continue
        s, lateral = _arc(ax, xyz[sel])
        assert lateral.max() < 2.0  # car bodies are 2.8-2.9 m wide, on the axis
        r = rel(s, t[sel])
        assert r.min() > -0.5 and r.max() < length + 0.5  # on the train, where it is then
        for name, when in (("column", t[sel]), ("sweep end", times[k])):
            m = np.mod(rel(s, when), ln + 0.8)  # inside the 0.8 m gaps between the cars?
            in_gaps[name] += int(((m > ln + 0.15) & (m < ln + 0.65)).sum())
        seen += 1
    assert seen >= 10
    # placed at each column's time, no point falls between two cars; placed at the sweep
    # end (one time per scan: 3-4 m off at 110 + 100 km/h) hundreds do
    assert in_gaps["column"] == 0 and in_gaps["sweep end"] > 300, in_gaps


def test_parked_trains_stand_beside_the_route(trip, axes):
    meta = json.loads((trip / "trip.json").read_text())
    parked = meta["trains"]["parked"]
    assert parked and meta["trains"]["mode"] == "both"
    instances = {r["instance"] for r in parked + meta["trains"]["passing"]}
    assert len(instances) == len(parked) + 1  # one instance per train
    n = 0
    for _, xyz, _, lab in _scans(trip, meta):
        sem, inst = semantic_kitti_split(lab)
        for rec in parked:
            sel = (sem == 69) & (inst == rec["instance"])
            if sel.any():
                s, lateral = _arc(axes[rec["axis"]], xyz[sel])
                assert (s > rec["s0_m"] - 0.5).all() and (s < rec["s1_m"] + 0.5).all()
                assert lateral.max() < 2.5  # on the chord of a curved branch
                n += sel.sum()
    assert n > 1000
    assert meta["counts"]["points_per_code"]["69"] > n
    assert {r["axis"] for r in parked} <= {"A", "B", "C"}
    assert "turnouts" in meta and len(meta["turnouts"]) == 3  # the network's three switches


def test_same_seed_same_bytes_with_trains(trip, tmp_path):
    again = generate_trip(tmp_path / "b", progress=False, **OPTS)
    files = sorted(p.relative_to(trip) for p in trip.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    for f in files:
        assert (trip / f).read_bytes() == (again / f).read_bytes(), f


def test_trains_option_is_checked(tmp_path):
    with pytest.raises(SettingError, match="trains must be one of"):
        generate_trip(tmp_path / "x", seed=0, duration=0.1, trains="many", progress=False)
    assert not (tmp_path / "x").exists()


def test_reflectivity_per_code():
    table = LidarScene(np.zeros((0, 3)), np.zeros((0, 3), np.int32), [], []).table
    want = {65: 0.35, 66: 0.4, 67: 0.35, 68: 0.3, 69: 0.3, 99: 0.3, 10: 0.6}
    assert {c: table[c] for c in want} == want
