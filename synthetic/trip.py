"""A synthetic trip: network, route, scene, train-LiDAR scans, GNSS and an OSM map.

``generate_trip`` writes a KITTI / SemanticKITTI trip folder (see synthetic/README.md). The scene is
built once per trip and each scan is ray-cast against it. Every random draw comes from
generators seeded from ``seed``, so the same seed and options give byte-identical files.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from synthetic import trip_trains
from synthetic.gnss import (
    GnssConfig,
    draw_gnss_config,
    simulate_gnss,
    write_gnss_csv,
    zones_along_route,
    zones_where,
)
from synthetic.lidar import LidarConfig, LidarScene
from synthetic.limits import SettingError, check, check_duration
from synthetic.network import Network, build_network
from synthetic.osm import LocalFrame, draw_frame, dump_frame, write_osm
from synthetic.outdir import TRIP_OUTPUTS, prepare_outdir
from synthetic.route import Route, SpeedProfile, Trajectory, draw_route, draw_speed_profile
from synthetic.sensor_config import lidar_config
from synthetic.track import cant_base

LOOKAHEAD_M = 250.0  # scene beyond the last pose, so the last scans see 200 m ahead
SLACK_M = 800.0  # extra route length, to move the start so that a stop is at the platform


def preset(rng: np.random.Generator, poles: str) -> dict:
    """Scene overrides for ``many`` (electrified, urban) and ``few`` (mostly unelectrified)."""
    u = rng.uniform
    if poles == "many":
        return {"electrified": True, "electrified_fraction": 1.0, "mast_spacing": u(40, 60),
                "n_buildings": int(rng.integers(3, 8)), "lamp_posts": True,
                "station": True, "overbridge": bool(rng.random() < 0.7),
                "n_signals": 3}  # fmt: skip
    if poles == "few":
        return {"electrified": bool(rng.random() < 0.4), "electrified_fraction": u(0.15, 0.35),
                "n_buildings": int(rng.integers(0, 2)), "lamp_posts": False,
                "station": bool(rng.random() < 0.3), "trees_per_ha": u(20, 60),
                "n_signals": int(rng.integers(0, 3))}  # fmt: skip
    raise ValueError(f"poles must be 'many' or 'few', not {poles!r}")


@dataclass
class World:
    """Everything a trip is rendered from."""

    net: Network
    route: Route
    speed: SpeedProfile
    traj: Trajectory
    scene: object
    lidar: LidarScene
    frame: LocalFrame
    scene_overrides: dict
    stop_at_platform: bool = False


def _rngs(seed: int) -> dict[str, np.random.Generator]:
    names = ("speed", "net", "route", "scene", "frame", "osm", "gnss", "scan", "sensor", "trains")
    return {n: np.random.default_rng([seed, i]) for i, n in enumerate(names)}


def prepare_world(rng: np.random.Generator | int, duration: float, poles: str = "many",
                  lidar: LidarConfig | None = None,
                  v_range_kmh: tuple[float, float] = (60.0, 160.0),
                  **scene_overrides) -> World:  # fmt: skip
    """Draw network, route and scene for a trip of ``duration`` s at line speeds
    ``v_range_kmh`` (no scans cast yet)."""
    from synthetic.scene import SceneParams, build_scene

    seed = int(rng if isinstance(rng, int) else rng.integers(2**31))
    r = _rngs(seed)
    lidar = lidar or LidarConfig()
    speed = draw_speed_profile(r["speed"], duration, v_range_kmh)
    need = float(speed.s[-1]) + LOOKAHEAD_M + SLACK_M
    net = build_network(r["net"], need + 60.0)
    route = draw_route(r["route"], net, need)
    traj = Trajectory(route, speed, height=lidar.height_m)
    overrides = {**preset(r["scene"], poles), **scene_overrides}
    params = SceneParams.draw(r["scene"], **overrides)
    route.gauge = cant_base(params.gauge)  # the train rolls with the cant of this gauge
    scene = build_scene(net.axes(), params, r["scene"])
    world = World(net, route, speed, traj, scene, LidarScene.from_scene(scene, lidar),
                  draw_frame(r["frame"]), overrides)  # fmt: skip
    world.stop_at_platform = _stop_at_platform(world)
    return world


def _zones(world: World) -> tuple[list, list]:
    """Trip-distance intervals without GNSS (under the bridge, in the tunnel) and with
    multipath (station)."""
    truth, axes = world.scene.truth, world.scene.axes
    outages, multipath = [], []
    bridge = truth.get("plan", {}).get("bridge")
    if bridge:
        xy = axes[bridge["axis"]].xyz[bridge["vertex"], :2]
        outages = zones_along_route(world.route, xy[None], np.array([bridge["width"] / 2]))
    tunnel = getattr(world.scene, "tunnel", None)
    if tunnel is not None:
        outages += zones_where(world.route, tunnel.contains(world.route.points[:, :2]))
    plat = truth.get("platform")
    if plat:
        ax = axes[plat["axis"]].xyz
        xy, half = ax[(plat["v0"] + plat["v1"]) // 2, :2], abs(plat["v1"] - plat["v0"]) / 2
        multipath = zones_along_route(world.route, xy[None], np.array([half + 50.0]))
    if not multipath:  # no platform drawn: the train still stops at stations
        multipath = [(s - 100.0, s + 100.0) for _, _, s in world.speed.stops]
    return outages, multipath


def _stop_at_platform(world: World) -> bool:
    """Shift the trip start along the route so that a station stop is at the platform."""
    plat, route = world.scene.truth.get("platform"), world.route
    if not plat or not world.speed.stops:
        return False
    xy = world.scene.axes[plat["axis"]].xyz[(plat["v0"] + plat["v1"]) // 2, :2]
    d = np.linalg.norm(route.points[:, :2] - xy, axis=1)
    if d.min() > 12.0:
        return False
    target = route.arc[int(np.argmin(d))] - world.speed.stops[-1][2]
    hi = route.length - world.speed.s[-1] - LOOKAHEAD_M
    route.s0 = float(np.clip(target, 20.0, max(hi, 20.0)))
    return bool(abs(route.s0 - target) < 20.0)


def _write_poses(outdir: Path, times: np.ndarray, poses: np.ndarray) -> None:
    kitti = [" ".join(f"{v:.9e}" for v in p[:3].reshape(-1)) for p in poses]
    (outdir / "poses.txt").write_text("\n".join(kitti) + "\n")
    q = Rotation.from_matrix(poses[:, :3, :3]).as_quat()  # x, y, z, w
    tum = [f"{t:.6f} " + " ".join(f"{v:.9f}" for v in (*p[:3, 3], *qq))
           for t, p, qq in zip(times, poses, q, strict=True)]  # fmt: skip
    (outdir / "poses_tum.txt").write_text("\n".join(tum) + "\n")
    (outdir / "times.txt").write_text("\n".join(f"{t:.6e}" for t in times) + "\n")


def _progress(items, enabled: bool, label: str):
    if not enabled:
        yield from items
        return
    from rich.progress import track

    yield from track(items, description=label, transient=True)


def generate_trip(
    outdir: str | Path,
    seed: int = 0,
    duration: float = 60.0,
    poles: str = "many",
    *,
    lidar: LidarConfig | None = None,
    sensor: str | None = None,
    randomise: bool = False,
    gnss: GnssConfig | None = None,
    gauge: float | None = None,
    trains: str = "none",
    progress: bool = True,
    overwrite: bool | None = None,
    **options,
) -> Path:
    """Write a trip folder; ``options`` set LidarConfig fields (``channels``, ``columns``,
    ``deskewed``, ``ego``, ...) or, prefixed ``scene_``, SceneParams fields
    (``scene_station=False``).

    ``sensor`` names a preset (os1-64, os1-128, os2-128, hdl-64e, generic; default: ``lidar``
    or the generic sensor); ``randomise`` draws the sensor and line speeds across their
    documented ranges (:data:`synthetic.sensors.RANDOM_RANGES`). ``gauge`` (m, default 1.435)
    sets the rails, sleepers, the OSM ``gauge`` tag and the roll the cant gives the train.
    ``trains``: none, parked (beside the route), passing (on the other main track) or both
    (:mod:`synthetic.trip_trains`).
    Settings are checked against :data:`synthetic.limits.RANGES` first. ``overwrite``: None
    writes into ``outdir`` as it is; False refuses a non-empty folder; True first removes the
    trip files there (:func:`synthetic.outdir.prepare_outdir`).
    """
    lidar_opts = {k: v for k, v in options.items() if k in LidarConfig.model_fields}
    scene_opts = {k[6:]: v for k, v in options.items() if k.startswith("scene_")}
    unknown = set(options) - set(lidar_opts) - {f"scene_{k}" for k in scene_opts}
    if unknown:
        raise TypeError(f"unknown trip options: {sorted(unknown)}")
    if gauge is not None:
        scene_opts["gauge"] = float(check("gauge", gauge, "gauge"))
    check("seed", seed, "seed")
    cfg, v_range = lidar_config(_rngs(seed)["sensor"], sensor, randomise, lidar, **lidar_opts)
    check_settings(seed, duration, poles, cfg, gnss, trains)
    outdir = prepare_outdir(outdir, TRIP_OUTPUTS, overwrite)
    world = prepare_world(seed, duration, poles, cfg, v_range, **scene_opts)
    r = _rngs(seed)
    gcfg = gnss or draw_gnss_config(r["gnss"])
    period = 1.0 / cfg.rate_hz
    times = (np.arange(int(round(duration * cfg.rate_hz))) + 1) * period  # sweep ends
    poses = world.traj.poses(times)
    caster, train_rec = trip_trains.draw(world, r["trains"], trains, duration, LOOKAHEAD_M)
    counts: dict[int, int] = {}
    for k in _progress(range(len(times)), progress, "ray-casting scans"):
        col_t = times[k] - period + world.lidar.col_frac * period
        p = world.traj.poses(col_t) if cfg.motion_distortion else poses[k]
        ct = col_t if cfg.motion_distortion else np.full_like(col_t, times[k])
        extra = caster.at(ct, p[..., :3, 3])  # trains at the columns' times
        pts, lab = world.lidar.scan(p, np.random.default_rng([seed, 1000 + k]), ref=poses[k],
                                    extra=extra)  # fmt: skip
        pts.tofile(outdir / "velodyne" / f"{k:06d}.bin")
        lab.tofile(outdir / "labels" / f"{k:06d}.label")
        for c, n in zip(*np.unique(lab & 0xFFFF, return_counts=True), strict=True):
            counts[int(c)] = counts.get(int(c), 0) + int(n)
    _write_poses(outdir, times, poses)
    dump_frame(outdir / "frame.json", world.frame)
    outages, multipath = _zones(world)
    fixes = simulate_gnss(r["gnss"], world.traj, duration, gcfg, outages, multipath)
    write_gnss_csv(outdir / "gnss.csv", fixes, world.frame)
    truth = world.scene.truth
    masts = np.array([[*m["xy"], 0.0] for m in truth.get("masts", [])]).reshape(-1, 3)
    map_err = write_osm(outdir / "map.osm", world.net, masts, world.frame, r["osm"],
                        electrified=bool(truth.get("electrified", True)),
                        gauge=float(truth["params"]["gauge"]))  # fmt: skip
    meta = {
        "seed": seed, "duration_s": duration, "poles": poles, "lidar": cfg.model_dump(),
        "randomise": randomise, "v_range_kmh": v_range,
        "gnss": {**gcfg.model_dump(), "n_fixes": len(fixes), "outages_m": outages,
                 "multipath_m": multipath},
        "network": {**world.net.params, "edges": {e.id: [e.u, e.v, e.track, round(e.length, 3)]
                                                  for e in world.net.edges.values()}},
        "route": {"edges": world.route.edges, "s0_m": world.route.s0,
                  "stop_at_platform": world.stop_at_platform,
                  "length_m": world.route.length},
        "speed": world.speed.summary(), "scene_overrides": world.scene_overrides,
        "scene_params": truth.get("params", {}),
        "masts": [{"instance": m["instance"], "xy": m["xy"], "portal": m.get("portal", False)}
                  for m in truth.get("masts", [])],
        "map_errors": map_err, "counts": {"scans": len(times), "points_per_code": counts},
        "trains": train_rec, "turnouts": truth.get("turnouts", []),
    }  # fmt: skip
    (outdir / "trip.json").write_text(json.dumps(_plain(meta), indent=1, sort_keys=True) + "\n")
    return outdir


def check_settings(seed: int, duration: float, poles: str, cfg: LidarConfig,
                   gnss: GnssConfig | None = None, trains: str = "none") -> None:  # fmt: skip
    """Raise :class:`synthetic.limits.SettingError` for a setting outside its range."""
    check("seed", seed, "seed")
    for name in ("rate_hz", "channels", "columns", "hfov_deg", "max_range_m"):
        check(name.replace("_", "-"), getattr(cfg, name), name)
    check_duration(duration, cfg.rate_hz, "duration")
    if gnss is not None:
        check("gnss-rate-hz", gnss.rate_hz, "gnss rate_hz")
    if poles not in ("many", "few"):
        raise SettingError(f"poles must be 'many' or 'few' (got {poles!r})")
    if trains not in trip_trains.MODES:
        raise SettingError(f"trains must be one of {', '.join(trip_trains.MODES)} (got {trains!r})")


def _plain(x):
    """JSON-safe copy (numpy scalars and arrays, tuples)."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x
