"""The files of a trip folder: scans and labels, poses and times, GNSS, the OSM map, trip.json.

Each writer takes the drawn :class:`~synthetic.trip_world.World`; the layout is the KITTI /
SemanticKITTI one of synthetic/README.md.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from synthetic.gnss import GnssConfig, simulate_gnss, without_outage, write_gnss_csv
from synthetic.lidar import record
from synthetic.osm import dump_frame, write_osm
from synthetic.trip_world import World, gnss_zones


def write_poses(outdir: Path, times: np.ndarray, poses: np.ndarray) -> None:
    kitti = [" ".join(f"{v:.9e}" for v in p[:3].reshape(-1)) for p in poses]
    (outdir / "poses.txt").write_text("\n".join(kitti) + "\n")
    q = Rotation.from_matrix(poses[:, :3, :3]).as_quat()  # x, y, z, w
    tum = [
        f"{t:.6f} " + " ".join(f"{v:.9f}" for v in (*p[:3, 3], *qq))
        for t, p, qq in zip(times, poses, q, strict=True)
    ]
    (outdir / "poses_tum.txt").write_text("\n".join(tum) + "\n")
    (outdir / "times.txt").write_text("\n".join(f"{t:.6e}" for t in times) + "\n")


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


def write_trip_files(
    outdir: Path,
    world: World,
    r: dict[str, np.random.Generator],
    gcfg: GnssConfig,
    times: np.ndarray,
    poses: np.ndarray,
    counts: dict[int, int],
    run: dict,
) -> None:
    """Poses and times, frame.json, gnss.csv, map.osm and trip.json (after the scans).

    ``r`` are the trip's generators (:func:`synthetic.trip_world.rngs`): the fixes draw from
    ``r["gnss"]`` and the map's errors from ``r["osm"]``; ``run`` holds the trip's own
    settings (seed, duration, poles, randomise, line speeds, trains) for trip.json.
    """
    write_poses(outdir, times, poses)
    dump_frame(outdir / "frame.json", world.frame)
    outages, multipath = gnss_zones(world)
    fixes = simulate_gnss(r["gnss"], world.traj, run["duration_s"], gcfg, outages, multipath)
    if "gnss_outage_s" in run:
        fixes = without_outage(fixes, *run["gnss_outage_s"])
    write_gnss_csv(outdir / "gnss.csv", fixes, world.frame)
    truth = world.scene.truth
    masts = np.array([[*m["xy"], 0.0] for m in truth.get("masts", [])]).reshape(-1, 3)
    map_err = write_osm(
        outdir / "map.osm",
        world.net,
        masts,
        world.frame,
        r["osm"],
        electrified=bool(truth.get("electrified", True)),
        gauge=float(truth["params"]["gauge"]),
        **run.get("map_settings", {}),
    )
    meta = {
        **run,
        "lidar": record(world.lidar.cfg),
        "gnss": {
            **gcfg.model_dump(),
            "n_fixes": len(fixes),
            "outages_m": outages,
            "multipath_m": multipath,
        },
        "network": {
            **world.net.params,
            "edges": {
                e.id: [e.u, e.v, e.track, round(e.length, 3)] for e in world.net.edges.values()
            },
        },
        "route": {
            "edges": world.route.edges,
            "s0_m": world.route.s0,
            "stop_at_platform": world.stop_at_platform,
            "length_m": world.route.length,
        },
        "speed": world.speed.summary(),
        "scene_overrides": world.scene_overrides,
        "scene_params": truth.get("params", {}),
        "masts": [
            {
                "instance": m["instance"],
                "xy": m["xy"],
                "portal": m.get("portal", False),
                **({"design": m["design"]} if "design" in m else {}),
            }
            for m in truth.get("masts", [])
        ],
        **{k: truth[k] for k in ("mast_designs", "lookalikes", "head_spans") if k in truth},
        "map_errors": map_err,
        "counts": {"scans": len(times), "points_per_code": counts},
        "turnouts": truth.get("turnouts", []),
    }
    (outdir / "trip.json").write_text(json.dumps(_plain(meta), indent=1, sort_keys=True) + "\n")
