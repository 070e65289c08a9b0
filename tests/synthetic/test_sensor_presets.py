"""The train-LiDAR presets beyond the spinning roof units: a raster and a rosette unit ahead,
16- and 32-beam spinning units, a spinning unit on the cab front; scanned in a closed box so
that every ray hits something."""

import numpy as np
import pytest

from railseg.classes import semantic_kitti_split
from synthetic.lidar import LidarConfig, elevations, record
from synthetic.lidar_scene import LidarScene
from synthetic.sensor_config import lidar_config
from synthetic.sensors import EGO_CODE, PRESETS, SENSORS, preset_fields

QUAD = np.array([[0, 1, 2], [0, 2, 3]])
NEW = ("vlp-16", "hdl-32e", "os1-64-front", "at128", "avia")


def box_scene(cfg, half=40.0, floor=-3.8, ceiling=30.0, refl=None):
    """A closed box around the sensor: floor (code 2), walls and ceiling (code 6)."""
    h, f, c = half, floor, ceiling
    quads = [
        ([[-h, -h, f], [h, -h, f], [h, h, f], [-h, h, f]], 2),
        ([[-h, -h, c], [-h, h, c], [h, h, c], [h, -h, c]], 6),
        ([[h, -h, f], [h, -h, c], [h, h, c], [h, h, f]], 6),
        ([[-h, -h, f], [-h, h, f], [-h, h, c], [-h, -h, c]], 6),
        ([[-h, h, f], [h, h, f], [h, h, c], [-h, h, c]], 6),
        ([[-h, -h, f], [-h, -h, c], [h, -h, c], [h, -h, f]], 6),
    ]
    v = np.vstack([np.asarray(q, float) for q, _ in quads])
    tri = np.vstack([QUAD + 4 * k for k in range(len(quads))])
    code = np.repeat([k for _, k in quads], 2)
    r = None if refl is None else np.full(len(code), refl)
    return LidarScene(v, tri, code, np.zeros(len(code)), [], cfg, reflectance=r)


def cfg_of(name, **kw):
    return LidarConfig(**{**preset_fields(name), **kw})


def angles(pts):
    az = np.degrees(np.arctan2(pts[:, 1], pts[:, 0]))
    el = np.degrees(np.arctan2(pts[:, 2], np.hypot(pts[:, 0], pts[:, 1])))
    return az, el


def test_new_presets_have_their_datasheet_figures():
    assert set(NEW) <= set(SENSORS)
    for name, n, top, bottom in (("vlp-16", 16, 15.0, -15.0), ("hdl-32e", 32, 10.67, -30.67)):
        el = elevations(cfg_of(name))
        assert len(el) == n and el[0] == pytest.approx(top) and el[-1] == pytest.approx(bottom)
        assert np.diff(el) == pytest.approx(-(top - bottom) / (n - 1), abs=1e-3)
    assert -np.diff(elevations(cfg_of("vlp-16")))[0] == pytest.approx(2.0)
    at = cfg_of("at128")
    assert at.channels == 128 and at.columns == 1200 and not at.columns_per_rev
    assert at.hfov_deg == 120.0 and at.vfov_deg == pytest.approx((-12.5, 12.9))
    assert at.rate_hz == 10.0 and at.range_10pct_m == 200.0
    av = cfg_of("avia")
    assert av.pattern == "rosette" and av.channels * av.columns * av.rate_hz == 240_000
    front = cfg_of("os1-64-front")
    assert front.mount == "front" and front.columns_per_rev and front.height_m == 2.2
    for name in SENSORS:  # the rated figures hold for every preset
        p = PRESETS[name]
        assert p.min_range_m < p.range_10pct_m <= p.max_range_m and p.points_per_s > 0


@pytest.mark.parametrize("name", NEW)
def test_every_new_preset_casts_a_plausible_scan(name):
    cfg = cfg_of(name, dropout=0.0, **({"columns": 512} if cfg_of(name).columns_per_rev else {}))
    pts, lab = box_scene(cfg, floor=-cfg.height_m).scan(np.eye(4), np.random.default_rng(0))
    rays = cfg.channels * len(box_scene(cfg).col_frac)
    assert len(pts) == len(lab) and 0.6 * rays <= len(pts) <= rays
    sem = semantic_kitti_split(lab)[0]
    scene = pts[sem != EGO_CODE]
    az, el = angles(scene)
    if cfg.pattern == "rosette":  # a circle of 70.4 deg around the axis
        off = np.degrees(
            np.arccos(np.clip(scene[:, 0] / np.linalg.norm(scene[:, :3], axis=1), -1, 1))
        )
        assert off.max() <= cfg.hfov_deg / 2 + 0.5 and off.max() > cfg.hfov_deg / 2 - 3
        for quadrant in range(4):  # the petals reach every side
            q = (np.degrees(np.arctan2(scene[:, 2], scene[:, 1])) + 180) // 90 == quadrant
            assert q.sum() > 0.1 * len(scene)
    elif not cfg.columns_per_rev:  # a raster window ahead
        assert np.ptp(az) == pytest.approx(cfg.hfov_deg, abs=1.0) and np.abs(az).max() <= 60.5
        assert el.min() == pytest.approx(cfg.vfov_deg[0], abs=0.5)
        assert el.max() == pytest.approx(cfg.vfov_deg[1], abs=0.5)
    else:  # spinning: the whole vertical fan
        assert el.min() == pytest.approx(cfg.vfov_deg[0], abs=0.5)
        assert el.max() == pytest.approx(cfg.vfov_deg[1], abs=0.5)
        ahead = np.abs(az) < 90
        assert np.ptp(az[ahead]) > 170
        if cfg.mount == "roof":
            assert np.ptp(az) > 355


def test_the_rosette_differs_between_scans_and_repeats_for_its_seed():
    cfg = cfg_of("avia")
    a = box_scene(cfg).scan(np.eye(4), np.random.default_rng(1), index=3)
    b = box_scene(cfg).scan(np.eye(4), np.random.default_rng(1), index=3)
    assert a[0].tobytes() == b[0].tobytes() and a[1].tobytes() == b[1].tobytes()
    sc = box_scene(cfg)
    d3 = sc.dirs.copy()
    sc.scan(np.eye(4), np.random.default_rng(1), index=4)
    assert not np.allclose(d3, sc.dirs, atol=1e-3)
    other = box_scene(cfg.model_copy(update={"beam_seed": 5}))
    other.scan(np.eye(4), np.random.default_rng(1), index=3)
    assert not np.allclose(d3, other.dirs, atol=1e-3)

    def cells(dirs):  # 0.2-degree cells of the field of view the rays fall in
        return set(map(tuple, np.floor(5 * np.degrees(dirs[:, 1:] / dirs[:, :1])).astype(int)))

    one = cells(d3)
    assert len(one | cells(sc.dirs)) > 1.3 * len(one)  # more scans fill more of the view


def test_the_front_unit_sees_the_cab_behind_it_and_nothing_else():
    cfg = cfg_of("os1-64-front", columns=512, dropout=0.0)
    pts, lab = box_scene(cfg, floor=-cfg.height_m).scan(np.eye(4), np.random.default_rng(0))
    sem = semantic_kitti_split(lab)[0]
    behind = pts[:, 0] < 0
    assert behind.sum() > 0.3 * len(pts)
    assert (sem[behind] == EGO_CODE).all()  # no scene return behind the sensor
    assert (sem[~behind] != EGO_CODE).all() and (~behind).sum() > 0.4 * len(pts)
    assert (pts[behind, 0] >= -cfg.ego_behind_m - 0.1).all()  # the cab face and lamp housings
    masked = cfg.model_copy(update={"ego": "mask"})
    mp, _ = box_scene(masked, floor=-cfg.height_m).scan(np.eye(4), np.random.default_rng(0))
    assert (mp[:, 0] >= -0.05).all() and len(mp) == pytest.approx((~behind).sum(), rel=0.02)


@pytest.mark.parametrize("name", ["os1-64", "at128"])
def test_pitch_tilts_the_ground_in_the_written_frame(name):
    from synthetic.sensor_mount import mount_rotation

    pitch = -8.0
    cfg = cfg_of(name, pitch_deg=pitch, ego="none", range_noise_m=0.0, noise_weak_m=0.0)
    pose = np.eye(4)
    pose[:3, :3] = mount_rotation(pitch)  # the sensor frame in the (level) train frame
    pts, lab = box_scene(cfg, floor=-cfg.height_m).scan(pose, np.random.default_rng(0))
    g = pts[(semantic_kitti_split(lab)[0] == 2) & (np.abs(pts[:, 1]) < 10), :3].astype(float)
    assert len(g) > 200
    a, _, _ = np.linalg.lstsq(np.c_[g[:, 0], g[:, 1], np.ones(len(g))], g[:, 2], rcond=None)[0]
    assert np.degrees(np.arctan(a)) == pytest.approx(-pitch, abs=0.2)  # rises ahead by 8 deg
    world = g @ pose[:3, :3].T  # back in the train frame: level, at rail top
    assert world[:, 2] == pytest.approx(-cfg.height_m, abs=0.02)


def test_a_pitched_roof_unit_still_sees_its_roof_where_it_is():
    from synthetic.sensor_mount import mount_rotation

    cfg = cfg_of("os1-128", columns=512, pitch_deg=5.0)
    pose = np.eye(4)
    pose[:3, :3] = mount_rotation(5.0)
    pts, lab = box_scene(cfg, floor=-cfg.height_m).scan(pose, np.random.default_rng(0))
    ego = pts[semantic_kitti_split(lab)[0] == EGO_CODE, :3] @ pose[:3, :3].T
    assert len(ego) > 1000 and (ego[:, 0] < cfg.ego_ahead_m + 0.05).all()
    assert (ego[:, 2] < -cfg.ego_mount_m + 0.5).all()


def test_the_mounted_trajectory_is_the_pitched_sensor_frame():
    from synthetic.route import Trajectory
    from synthetic.sensor_mount import mount_rotation, mounted

    class Route:
        def axis_frame(self, s):
            s = np.atleast_1d(s)
            return np.c_[s, 0 * s, 0 * s], np.tile(np.eye(3), (len(s), 1, 1))

    class Speed:
        def distance(self, t):
            return 40.0 * np.asarray(t, float)

    level = Trajectory(Route(), Speed(), height=2.5)
    assert mounted(level, 0.0) is level
    tilted = mounted(level, -6.0)
    t = np.array([0.1, 0.2])
    p, q = level.poses(t), tilted.poses(t)
    np.testing.assert_allclose(q[:, :3, 3], p[:, :3, 3])  # same origin: GNSS truth unchanged
    np.testing.assert_allclose(q[:, :3, :3], p[:, :3, :3] @ mount_rotation(-6.0))
    assert np.degrees(np.arcsin(q[0, 2, 0])) == pytest.approx(-6.0)  # x axis points down


def test_trip_json_records_only_what_differs_from_a_level_float_grid():
    base, _ = lidar_config(np.random.default_rng(0), "os1-128")
    rec = record(base)
    assert "pitch_deg" not in rec and "intensity_convention" not in rec and "pattern" not in rec
    assert rec["sensor"] == "os1-128" and rec["height_m"] == 3.8
    cfg, _ = lidar_config(
        np.random.default_rng(0), "avia", pitch_deg=-4.0, intensity_convention="raw", height_m=2.0
    )
    rec = record(cfg)
    assert rec["pitch_deg"] == -4.0 and rec["intensity_convention"] == "raw"
    assert rec["height_m"] == 2.0 and rec["pattern"] == "rosette" and rec["mount"] == "front"


def test_trains_are_cast_by_rows_that_share_a_heading():
    from synthetic.sensor_patterns import row_groups

    for name in ("os1-128", "hdl-64e", "at128", "generic"):  # level grids: one group
        sc = box_scene(cfg_of(name, columns=512) if name != "at128" else cfg_of(name))
        assert sc.groups == [(0, sc.cfg.channels)]
    pitched = box_scene(cfg_of("os1-128", columns=512, pitch_deg=-10.0))
    assert 2 <= len(pitched.groups) <= 16 and pitched.groups[-1][1] == 128
    rosette = box_scene(cfg_of("avia"))
    assert rosette.groups == [(r, r + 1) for r in range(12)]  # every laser its own heading
    assert row_groups(np.zeros((0, 3)), 4, 0.0) == [(0, 0)]
