"""Ground truth from GNSS: look-ahead shortest-path matching against poses.txt and a walk."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railseg.errors import InputError
from railseg.localization.frame import read_frame
from railseg.localization.groundtruth import ground_truth_for_trip, ground_truth_from_gnss
from railseg.localization.railmap import RailMap
from railseg.localization.trajectory import poses_to_xyz_yaw, track_errors
from railseg.localization.trip_io import GnssFixes, read_gnss, read_poses, read_times
from synthetic.gnss import GnssConfig
from synthetic.trip import generate_trip

HELSINKI = Path(__file__).resolve().parents[1] / "data" / "helsinki.osm.pbf"


@pytest.fixture(scope="module")
def trip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("trip")
    gnss = GnssConfig(rate_hz=5.0, sigma_m=0.1, bias_sigma_m=0.2, p_dropout=0.0)
    return generate_trip(
        out,
        seed=21,
        duration=3,
        progress=False,
        channels=4,
        columns=64,
        gnss=gnss,
        scene_station=False,
    )  # no multipath: a station's is metres


def test_matches_the_truth_poses(trip: Path) -> None:
    frame = read_frame(trip / "frame.json")
    m = RailMap.from_osm(trip / "map.osm", frame)
    gt = ground_truth_for_trip(trip, m, frame)
    assert len(gt.t) == len(read_times(trip / "times.txt")) and gt.valid.all()
    poses = read_poses(trip / "poses.txt")
    xyz, yaw = poses_to_xyz_yaw(poses)  # (N, 3, 4): the rotation and translation columns
    along, cross, _ = track_errors(gt.xy, xyz[:, :2], yaw)
    rmse = {k: float(np.sqrt(np.mean(v**2))) for k, v in (("along", along), ("cross", cross))}
    assert rmse["cross"] < 0.35 and rmse["along"] < 1.0, rmse
    fixes = read_gnss(trip / "gnss.csv", frame)  # GNSS itself, at the fix times
    t = read_times(trip / "times.txt")
    truth = np.column_stack([np.interp(fixes.t, t, poses[:, q, 3]) for q in (0, 1)])
    inside = (fixes.t >= t[0]) & (fixes.t <= t[-1])
    raw = np.sqrt(np.mean(np.sum((fixes.xy - truth)[inside] ** 2, axis=1)))
    assert np.hypot(rmse["along"], rmse["cross"]) < raw + 0.35  # plus the map's meander (<= 0.3 m)
    again = ground_truth_for_trip(trip, m, frame)
    assert np.array_equal(gt.xy, again.xy)


def test_walk_through_switches_with_an_outage() -> None:
    m, rng = RailMap.from_osm(HELSINKI, 3067), np.random.default_rng(4)
    best: tuple = ([], [], [])
    for _ in range(30):  # the longest of 30 random walks, 1 m steps, through switches
        e, f, d = np.array([rng.integers(len(m.edges))]), np.array([0.5]), np.array([1])
        walk = []
        for _ in range(1500):
            e, f, d = m.move(e, f, d, np.array([1.0]), rng)
            walk.append((e[0], f[0], d[0]))
            if m.at_dead_end(e, f, d)[0]:
                break
        best = max(
            best, tuple(np.array(c) for c in zip(*walk, strict=True)), key=lambda w: len(w[0])
        )
    edge, frac, dirn = best
    assert len(edge) > 500 and len(set(edge.tolist())) >= 5
    t = np.arange(len(edge)) * 0.1  # 10 m/s, a scan every metre
    xy, heading = m.pose(edge, frac, dirn)
    i = np.arange(0, len(edge), 10)
    i = i[(i < 60) | (i > 200)]  # a 140 m outage (one that hides a switch is ambiguous)
    fixes = GnssFixes(t[i], xy[i] + rng.normal(0, 0.3, (len(i), 2)), np.zeros(len(i)),
                      np.full(len(i), 0.3))  # fmt: skip
    gt = ground_truth_from_gnss(m, fixes, t)
    v = gt.valid
    assert v.mean() > 0.95
    err = np.linalg.norm(gt.xy - xy, axis=1)[v]
    assert np.sqrt(np.mean(err**2)) < 0.4 and err.max() < 1.5
    assert (gt.edge == edge)[v].mean() > 0.98  # the right track through every switch
    turn = np.abs((gt.heading - heading + np.pi) % (2 * np.pi) - np.pi)[v]
    assert np.median(turn) < 0.05


def test_bad_gnss_is_one_line(tmp_path: Path, trip: Path) -> None:
    frame = read_frame(trip / "frame.json")
    with pytest.raises(InputError, match="GNSS file not found"):
        read_gnss(tmp_path / "gnss.csv", frame)
    (tmp_path / "gnss.csv").write_text("t,lat,lon,alt,std_m\n")
    with pytest.raises(InputError, match="no GNSS fix at all"):
        read_gnss(tmp_path / "gnss.csv", frame)
    (tmp_path / "gnss.csv").write_text("t,lat,lon,alt,std_m\n0,nan,nan,nan,nan\n")
    with pytest.raises(InputError, match="no GNSS fix at all"):
        read_gnss(tmp_path / "gnss.csv", frame)
    (tmp_path / "gnss.csv").write_text("t,lat,lon,alt,std_m\n0,52,10,40,0.1\n\n1,52,10\n")
    with pytest.raises(InputError, match="line 4 of the GNSS file has 3 values"):
        read_gnss(tmp_path / "gnss.csv", frame)
    (tmp_path / "gnss.csv").write_text("t,lat,lon,alt,std_m\n0,52,10,40,x\n")
    with pytest.raises(InputError, match="line 2 of the GNSS file holds a value that is not"):
        read_gnss(tmp_path / "gnss.csv", frame)
    (tmp_path / "gnss.csv").write_text("time,x\n0,1\n")
    with pytest.raises(InputError, match="header"):
        read_gnss(tmp_path / "gnss.csv", frame)
    (tmp_path / "gnss.csv").write_text("t,lat,lon,alt,std_m\n1,52,10,40,0.1\n0,52,10,40,0.1\n")
    with pytest.raises(InputError, match="not strictly increasing at line 3"):
        read_gnss(tmp_path / "gnss.csv", frame)
    m = RailMap.from_osm(trip / "map.osm", frame)
    far = GnssFixes(np.array([0.0]), np.array([[1e5, 1e5]]), np.zeros(1), np.ones(1), "g.csv")
    with pytest.raises(InputError, match=r"^g.csv: the GNSS fixes lie outside the map"):
        ground_truth_from_gnss(m, far, np.array([0.1]))
    lo, hi = np.vstack([e.xy for e in m.edges]).min(0), np.vstack([e.xy for e in m.edges]).max(0)
    grid = np.stack(np.meshgrid(*(np.linspace(lo[i], hi[i], 40) for i in (0, 1))), -1).reshape(
        -1, 2
    )
    off = grid[np.argmax(m.nearest(grid)[2])]  # inside the map's extent, far from every rail
    assert m.nearest(off[None])[2][0] > m.cfg.near_m
    aside = GnssFixes(np.array([0.0]), off[None], np.zeros(1), np.ones(1), "g.csv")
    with pytest.raises(InputError, match="map.osm: no rail within"):
        ground_truth_from_gnss(m, aside, np.array([0.1]))
