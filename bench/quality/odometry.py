"""Odometry drift on every sensor preset, leaving a stop: the replay's ICP against the truth.

    python -m bench.quality.odometry --work W [--presets os1-128 at128 ...] [--duration 40] \
        [--base 9400] [--out bench/results/odometry.md]

For each train-LiDAR preset of ``python -m synthetic trip --sensor`` one trip of
``--duration`` seconds that starts at a standstill: the first seed from ``--base + 100 k``
(k the preset's place in the list) whose drawn speed profile starts with a stop (a rule on
the speed profile alone, before anything is rendered; no seed of another bench). Each trip is
replayed (the classical pole detector, every GNSS fix) twice: with the slow odometry of
``odometry.slow_refine_m`` (the default) and without it (0). Printed per trip: the distance,
the top speed, ICP's forward motion summed over its constrained scans against the truth's
distance over them (drift, % of that distance), the same over the first 10 s (leaving the
stop), and the replay's ATE along the track. The issue's target: drift within 1 % on every
preset from a stop to 160 km/h.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from bench.paths import RESULTS
from railseg.localization.config import LocalizationConfig
from railseg.localization.consistency import odometry_drift
from railseg.localization.odometry import OdometryConfig
from railseg.localization.replay import replay
from synthetic.route import draw_speed_profile
from synthetic.sensor_config import lidar_config
from synthetic.sensor_presets import SENSORS
from synthetic.trip import generate_trip
from synthetic.trip_world import rngs


def stopped_seed(sensor: str, base: int, duration: float) -> int:
    """The first seed from ``base`` whose speed profile starts at a standstill."""
    for seed in range(base, base + 100):
        r = rngs(seed)
        v_range = lidar_config(r["sensor"], sensor)[1]
        prof = draw_speed_profile(r["speed"], duration, v_range)
        if prof.stops and prof.stops[0][0] == 0.0:
            return seed
    raise SystemExit(f"{sensor}: no seed in {base}-{base + 99} starts at a standstill")


def standing_parser(doc: str, base: int, out: str) -> argparse.ArgumentParser:
    """The arguments of a bench over one standing-start trip per preset."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--work", type=Path, required=True)
    ap.add_argument("--presets", nargs="*", default=list(SENSORS), choices=list(SENSORS))
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--base", type=int, default=base)
    ap.add_argument("--out", type=Path, default=RESULTS / out)
    return ap


def standing_trip(work: Path, sensor: str, base: int, duration: float) -> tuple[Path, int, dict]:
    """The preset's standing-start trip in ``work`` (written if missing): its folder, its seed
    and its speed summary (``trip.json``)."""
    seed = stopped_seed(sensor, base + 100 * SENSORS.index(sensor), duration)
    trip = work / f"{sensor}_{seed}"
    if not (trip / "trip.json").is_file():
        generate_trip(trip, seed, duration, sensor=sensor, progress=False, overwrite=True)
    return trip, seed, json.loads((trip / "trip.json").read_text())["speed"]


def run(trip: Path, out: Path, slow: float) -> dict:
    cfg = LocalizationConfig(odometry=OdometryConfig(slow_refine_m=slow))
    res = replay(trip, out, landmarks="classical", cfg=cfg, progress=False, keep_inputs=True)
    truth = np.loadtxt(out / "groundtruth.tum")[:, 1:3]
    dx = np.array(
        [np.nan if s.step is None or s.step.degenerate else s.step.dx for s in res.inputs]
    )
    dx[0] = np.nan  # the first scan moves nothing
    first = int(np.count_nonzero(res.times - res.times[0] < 10.0 - 1e-9))  # the first 10 s
    early = odometry_drift(dx[:first], truth[:first])
    return {
        "drift": odometry_drift(dx, truth)["drift_pct"],
        "early": early["drift_pct"],
        "early_m": early["distance_m"],
        "ate": res.metrics["ate_along"],
    }


def main() -> None:
    a = standing_parser(__doc__, 9400, "odometry.md").parse_args()
    rows = []
    for sensor in a.presets:
        trip, seed, speed = standing_trip(a.work, sensor, a.base, a.duration)
        on, off = (run(trip, a.work / f"r_{sensor}_{s}", s) for s in (1.0, 0.0))
        rows.append(
            f"| {sensor} | {seed} | {speed['distance_m']:.0f} m | {speed['v_max_kmh']:.0f} km/h "
            f"| {off['drift']:+.2f} -> **{on['drift']:+.2f}** % "
            f"| {off['early']:+.1f} -> {on['early']:+.1f} % of {on['early_m']:.1f} m "
            f"| {off['ate']['rmse']:.2f} -> {on['ate']['rmse']:.2f} |"
        )
        print(rows[-1], flush=True)
    text = (
        "# Odometry drift on every sensor preset, leaving a stop (`python -m "
        "bench.quality.odometry`)\n\n"
        f"Command: `python -m bench.quality.odometry --work W --duration {a.duration:g} "
        f"--base {a.base}`. Each trip starts at a standstill; drift is ICP's forward motion "
        "over its constrained scans against the truth's distance over them, without the slow "
        "odometry (`odometry.slow_refine_m: 0`) -> with it (the default); the replay's ATE "
        "along the track (m, classical poles, every GNSS fix) the same way.\n\n"
        "| preset | seed | distance | top speed | drift, whole trip | drift, first 10 s "
        "| ATE along |\n|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n"
    )
    a.out.write_text(text)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
