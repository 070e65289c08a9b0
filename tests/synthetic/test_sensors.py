"""Train-LiDAR sensor presets: beam tables, detection and noise by signal, dual returns, own-train
returns, motion distortion at line speed and ``randomise``."""

import numpy as np
import pytest

from railseg.classes import semantic_kitti_split
from synthetic.lidar import LidarConfig, column_azimuths, elevations
from synthetic.lidar_scene import LidarScene
from synthetic.limits import SettingError
from synthetic.scan_effects import detect_probability, range_sigma, signal
from synthetic.sensor_config import lidar_config
from synthetic.sensors import EGO_CODE, PRESETS, RANDOM_RANGES, draw_sensor, preset_fields
from synthetic.wire import Wire

QUAD = np.array([[0, 1, 2], [0, 2, 3]])


def _quad(corners, code, inst=0):
    return np.asarray(corners, float), QUAD, [code, code], [inst, inst]


def _scene(cfg, parts, wires=(), refl=None):
    v, f, c, i, n = [], [], [], [], 0
    for pv, pf, pc, pi in parts:
        v.append(pv), f.append(pf + n), c.extend(pc), i.extend(pi)
        n += len(pv)
    r = None if refl is None else np.full(len(c), refl)
    return LidarScene(np.vstack(v), np.vstack(f), c, i, list(wires), cfg, reflectance=r)


def _ground(z=-3.8, half=300.0):
    return _quad([[-half, -half, z], [half, -half, z], [half, half, z], [-half, half, z]], 2)


def _wall(x, code=6, half=400.0, h=400.0):
    return _quad([[x, -half, -h], [x, half, -h], [x, half, h], [x, -half, h]], code)


def _pole(x, y, half=0.2, h=8.0, z0=-3.8, inst=5):
    v = np.array([[x + sx * half, y + sy * half, z] for z in (z0, z0 + h)
                  for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])  # fmt: skip
    f = np.array([[0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4],
                  [3, 4, 7], [4, 5, 6], [4, 6, 7]])  # fmt: skip
    return v, f, [15] * 10, [inst] * 10


def _cfg(name, **kw):
    return LidarConfig(**{**preset_fields(name), **kw})


def test_beam_tables_match_the_datasheets():
    for name, fov, n in (("os1-64", 45.0, 64), ("os1-128", 45.0, 128), ("os2-128", 22.5, 128)):
        el = elevations(_cfg(name))
        assert len(el) == n and el.max() - el.min() == pytest.approx(fov)
        np.testing.assert_allclose(np.diff(el), -fov / (n - 1), atol=1e-3)  # uniform
    el = elevations(_cfg("hdl-64e"))
    assert len(el) == 64 and el[0] == pytest.approx(2.0) and el[-1] == pytest.approx(-24.9)
    step = -np.diff(el)
    assert step[:31] == pytest.approx(1 / 3, abs=0.01)  # upper block, ~1/3 deg
    assert step[32:] == pytest.approx(0.517, abs=0.01)  # lower block, ~1/2 deg
    assert PRESETS["hdl-64e"].dual == "last" and PRESETS["os1-128"].dual == "second"
    for cols in (512, 1024, 2048):
        az, frac = column_azimuths(_cfg("os1-128", columns=cols))
        assert len(az) == cols and np.all(np.diff(frac) > 0) and frac[-1] < 1
    az, _ = column_azimuths(_cfg("os1-128", hfov_deg=120.0))
    assert np.degrees(np.abs(az)).max() <= 60 and len(az) == pytest.approx(1024 / 3, abs=1)


def test_channels_keep_evenly_spread_beams():
    cfg, _ = lidar_config(np.random.default_rng(0), "os1-128", channels=32)
    el = elevations(cfg)
    assert cfg.channels == len(el) == 32 and el.max() - el.min() == pytest.approx(45.0)
    with pytest.raises(SettingError, match="between 1 and 64 for --sensor hdl-64e"):
        lidar_config(np.random.default_rng(0), "hdl-64e", channels=65)
    generic, _ = lidar_config(np.random.default_rng(0), "generic", channels=200)
    assert len(elevations(generic)) == 200 and elevations(generic)[0] == 15.0


def test_detection_and_noise_follow_the_signal():
    cfg = _cfg("os1-128", dropout=0.0)
    rated = signal(0.1, 1.0, 1.0, cfg.range_10pct_m, 1.0)
    assert detect_probability(np.array([rated]), cfg)[0] == pytest.approx(0.9)
    far = signal(0.1, 1.0, 1.0, 2 * cfg.range_10pct_m, 1.0)
    near = signal(0.1, 1.0, 1.0, 10.0, 1.0)
    assert detect_probability(np.array([far]), cfg)[0] < 0.4
    assert detect_probability(np.array([near]), cfg)[0] > 0.999
    sig = range_sigma(np.array([near, rated, far, 1e6]), cfg)
    assert sig[1] == pytest.approx(cfg.noise_weak_m) and sig[2] > sig[1] > sig[0]
    assert sig[0] == pytest.approx(cfg.noise_weak_m * 10.0 / cfg.range_10pct_m)  # 1 / sqrt(s)
    assert sig[3] == cfg.range_noise_m  # the datasheet's floor for strong echoes
    # a dark wall at the rated range: about 90 % of the rays come back, with more noise
    for x, lo, hi in ((cfg.range_10pct_m, 0.82, 0.95), (12.0, 0.985, 1.01)):
        c = _cfg("os1-128", dropout=0.0, beam_gain_sigma=0.0, hfov_deg=10.0, ego="none",
                 elevations_deg=(0.2, 0.1, 0.0, -0.1, -0.2), channels=5, columns=4096)  # fmt: skip
        sc = _scene(c, [_wall(x)], refl=0.1)  # cos = 1 at normal incidence
        pts, _ = sc.scan(np.eye(4), np.random.default_rng(0))
        assert lo * len(sc.dirs) <= len(pts) <= hi * len(sc.dirs)


def test_dual_returns_see_a_wire_and_the_wall_behind():
    cfg = _cfg("os1-128", columns=2048, hfov_deg=20.0, ego="none", elevations_deg=(0.0,),
               channels=1, beam_gain_sigma=0.0, dropout=0.0)  # fmt: skip
    ys = np.linspace(-40, 40, 81)
    wire = Wire(np.c_[np.full(81, 20.0), ys, np.zeros(81)], 14, 0.05)
    single = _scene(cfg, [_wall(30.0)], [wire]).scan(np.eye(4), np.random.default_rng(0))
    dual_cfg = cfg.model_copy(update={"dual_returns": True})
    dual = _scene(dual_cfg, [_wall(30.0)], [wire]).scan(np.eye(4), np.random.default_rng(0))
    s1, s2 = semantic_kitti_split(single[1])[0], semantic_kitti_split(dual[1])[0]
    assert len(dual[0]) > len(single[0])
    assert (s1 == 14).sum() > 0.9 * len(s1)  # the wire in front is the stronger echo here
    assert (s2 == 14).sum() >= (s1 == 14).sum() and (s2 == 6).sum() >= 0.9 * len(s1)


def test_own_train_is_labelled_or_masked():
    base = _cfg("os1-128", columns=512)
    pose = np.eye(4)
    sc = _scene(base, [_ground()])
    pts, lab = sc.scan(pose, np.random.default_rng(0))
    sem = semantic_kitti_split(lab)[0]
    ego = sem == EGO_CODE
    assert ego.sum() > 1000
    p = pts[ego, :3]
    assert (p[:, 0] < base.ego_ahead_m + 0.05).all() and (np.abs(p[:, 1]) < 1.5).all()
    assert (p[:, 2] < -base.ego_mount_m + 0.5).all()  # the roof and what stands on it
    masked = _scene(base.model_copy(update={"ego": "mask"}), [_ground()])
    mp, ml = masked.scan(pose, np.random.default_rng(0))
    assert not (semantic_kitti_split(ml)[0] == EGO_CODE).any()
    assert len(mp) == pytest.approx(len(pts) - ego.sum(), rel=0.02)
    none = _scene(base.model_copy(update={"ego": "none"}), [_ground()])
    npts, nlab = none.scan(pose, np.random.default_rng(0))
    behind = (npts[:, 0] < -5) & (np.abs(npts[:, 1]) < 1.4)
    assert not (semantic_kitti_split(nlab)[0] == EGO_CODE).any() and behind.sum() > 100
    assert not ((pts[:, 0] < -5) & (np.abs(pts[:, 1]) < 1.4) & (sem == 2)).any()


def _sweep(speed_ms, cfg, t_end=0.1):
    """Per-column poses of a sweep ending at ``t_end`` at constant speed along x."""
    period = 1.0 / cfg.rate_hz
    t = t_end - period + column_azimuths(cfg)[1] * period
    poses = np.tile(np.eye(4), (len(t), 1, 1))
    poses[:, 0, 3] = speed_ms * t
    end = np.eye(4)
    end[0, 3] = speed_ms * t_end
    return poses, end


@pytest.mark.parametrize("name", ["os1-128", "hdl-64e"])
def test_motion_distortion_at_160_kmh_smears_a_pole_and_deskew_removes_it(name):
    v = 160 / 3.6
    cfg = _cfg(name, ego="none", range_noise_m=0.0, noise_weak_m=0.0, dropout=0.0)
    poses, end = _sweep(v, cfg)
    parts = [_ground(), _pole(end[0, 3] - 12.0, 0.0)]  # behind the train, at the sweep seam
    for deskewed, lo, hi in ((False, 4.0, 4.9), (True, 0.0, 0.45)):
        c = cfg.model_copy(update={"deskewed": deskewed})
        pts, lab = _scene(c, parts).scan(poses, np.random.default_rng(0), ref=end)
        pole = pts[semantic_kitti_split(lab)[0] == 15]
        assert len(pole) > 20
        spread = np.ptp(pole[:, 0])
        assert lo <= spread <= hi, (deskewed, spread)  # 0.1 s at 44.4 m/s is 4.44 m
    still, _ = _scene(cfg, parts).scan(end, np.random.default_rng(0))
    assert len(still) > 1000


def test_randomise_draws_inside_the_documented_ranges():
    seen = set()
    for k in range(12):
        f, (lo, hi) = draw_sensor(np.random.default_rng(k))
        seen.add(f["sensor"])
        assert RANDOM_RANGES["v_min_kmh"][0] <= lo <= hi <= RANDOM_RANGES["v_max_kmh"][1]
        for key in ("height_m", "ego_ahead_m", "ego_mount_m", "beam_gain_sigma", "dropout"):
            assert RANDOM_RANGES[key][0] <= f[key] <= RANDOM_RANGES[key][1]
        p = PRESETS[f["sensor"]]
        assert f["columns"] in p.columns and f["columns"] * f["rate_hz"] <= 20_480 + 1e-9
        assert not f["dual_returns"] or p.dual
        LidarConfig(**f)
    assert len(seen) >= 3
    a, _ = lidar_config(np.random.default_rng(5), "os2-128", randomise=True)
    b, _ = lidar_config(np.random.default_rng(5), "os2-128", randomise=True)
    assert a == b and a.sensor == "os2-128" and a.channels == 128
