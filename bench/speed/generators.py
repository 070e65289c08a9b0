"""Time the synthetic generators: one 200 m ALS tile at 30 pts/m2 (target <= 5 s on 2 cores).

Prints the stages side by side (scene, ray casting, LAZ writes), the time of one train-LiDAR
scan per sensor preset (target <= 0.2 s; ``--scans-only`` skips the ALS part) and, with
``--trip 60``, of a whole 60 s os1-128 trip at 10 Hz with the command line's default trains
(parked and passing; target < 3 min). Writes ``bench/results/synthetic.txt`` afresh, with the
load average before and after (``--append`` adds to it instead).

    python -m bench.speed.generators [--trip 60] [--scans-only] [--append]
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from bench import paths


def bench_als(
    size: float = 200.0, density: float = 30.0, seed: int = 0, index: int = 0, ideal: bool = False
) -> dict:
    """Seconds per stage for one tile (default survey; ``ideal``: error model off)."""
    import open3d  # noqa: F401  (import time is not part of a tile)

    from synthetic import tiles
    from synthetic.alignment import draw_corridor
    from synthetic.als_scan import ALSParams, sample_als
    from synthetic.scene import SceneParams, build_scene

    ss = np.random.SeedSequence([seed, index]).spawn(3)
    r_cor, r_scene, r_als = (np.random.default_rng(s) for s in ss)
    t0 = time.perf_counter()
    cor = draw_corridor(r_cor, size * np.sqrt(2) + 120, centre=(size / 2, size / 2, 5.0))
    scene = build_scene(
        cor.axes, SceneParams.draw(r_scene), r_scene, extent=(-15.0, -15.0, size + 15, size + 15)
    )
    t1 = time.perf_counter()
    als = ALSParams.draw(
        r_als,
        density=density,
        track_heading=cor.heading,
        track_point=(size / 2, size / 2),
        errors=not ideal,
    )
    pts = sample_als(scene, als, r_als, (0, 0, size, size))
    t2 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        t3 = time.perf_counter()
        tiles.write_tile(tmp, seed, index, size=size, density=density, ideal=ideal)
        t4 = time.perf_counter()
        n_files = len(list(Path(tmp).iterdir()))
    return {
        "scene_s": t1 - t0,
        "als_s": t2 - t1,
        "points": len(pts["xyz"]),
        "triangles": len(scene.meshes.triangles),
        "tile_total_s": t4 - t3,
        "files": n_files,
    }


def bench_trip(duration: float, seed: int = 9, trains: str = "both") -> float:
    """Seconds to write a whole trip (scene, scans, labels, poses, GNSS, map), os1-128."""
    from synthetic.trip import generate_trip

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        generate_trip(
            Path(tmp) / "trip",
            seed=seed,
            duration=duration,
            progress=False,
            sensor="os1-128",
            trains=trains,
        )
        return time.perf_counter() - t0


def bench_scan(n: int = 10, sensor: str = "generic", seed: int = 0) -> tuple[float, float]:
    """Seconds per scan of preset ``sensor`` (whole revolution, own train labelled, motion
    distortion: one pose per column) along a synthetic trip's route, and points per scan."""
    from synthetic.sensor_config import lidar_config
    from synthetic.trip import prepare_world

    cfg, _ = lidar_config(np.random.default_rng(seed), sensor)
    world = prepare_world(
        np.random.default_rng(seed), duration=max(n / cfg.rate_hz, 5.0), poles="many", lidar=cfg
    )
    rng, period = np.random.default_rng(seed), 1.0 / cfg.rate_hz
    times = (np.arange(n + 1) + 1) * period
    world.lidar.scan(world.traj.poses(times[0]), rng)  # builds the BVH
    t0, points = time.perf_counter(), 0
    for t in times[1:]:
        poses = world.traj.poses(t - period + world.lidar.col_frac * period)
        points += len(world.lidar.scan(poses, rng, ref=poses[-1])[0])
    return (time.perf_counter() - t0) / n, points / n


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trip", type=float, default=0.0, help="also time a trip of this many s")
    ap.add_argument("--scans-only", action="store_true", help="time the train-LiDAR part only")
    ap.add_argument("--trains", default="both", help="trains of the --trip trip (default both)")
    ap.add_argument("--append", action="store_true", help="append to the results file")
    args = ap.parse_args()
    load0, lines = os.getloadavg(), []
    for ideal in () if args.scans_only else (True, False):  # side by side: the error model's cost
        r = bench_als(ideal=ideal)
        tag = "ideal" if ideal else "error model"
        lines += [
            f"ALS 200 m tile @30 pts/m2, {tag}: scene {r['scene_s']:.2f} s + ray casting "
            f"{r['als_s']:.2f} s ({r['points'] / 1e6:.2f} M points, "
            f"{r['triangles'] / 1e3:.0f} k triangles)",
            f"ALS full tile, {tag}, incl. 2 LAZ + json ({r['files']} files): "
            f"{r['tile_total_s']:.2f} s (target <= 5 s)",
        ]
    from synthetic.sensor_presets import SENSORS

    for sensor in SENSORS:
        dt, pts = bench_scan(sensor=sensor)
        lines.append(
            f"train-LiDAR scan, {sensor}: {dt:.3f} s, {pts / 1e3:.1f} k points (target <= 0.2 s)"
        )
    if args.trip:
        t = bench_trip(args.trip, trains=args.trains)
        lines.append(
            f"trip of {args.trip:.0f} s at 10 Hz, os1-128, trains {args.trains}: "
            f"{t:.1f} s (target < 180 s for 60 s)"
        )
    load = "load average (1/5/15 min) {:.2f} {:.2f} {:.2f}"
    lines.append(
        f"{os.cpu_count()} cores; before: {load.format(*load0)}; after: "
        f"{load.format(*os.getloadavg())}"
    )
    text = "\n".join(lines)
    print(text)
    out = paths.RESULTS / "synthetic.txt"
    out.parent.mkdir(exist_ok=True)
    with out.open("a" if args.append else "w") as f:
        f.write(time.strftime("%Y-%m-%d %H:%M ") + text.replace("\n", "\n  ") + "\n")


if __name__ == "__main__":
    main()
