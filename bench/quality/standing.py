"""Standing starts on every sensor preset: one scan's view counted once, against every scan.

    python -m bench.quality.standing --work W [--presets os1-128 at128 ...] [--duration 40] \
        [--base 49400] [--scene-full-m 1] [--out bench/results/localization_standing.md]

For each train-LiDAR preset of ``python -m synthetic trip --sensor`` one trip of
``--duration`` seconds that starts at a standstill (the first seed from ``--base + 100 k``
whose speed profile starts with a stop, as ``bench.quality.odometry`` draws them; the default
base is no other bench's and was never used to develop the filter). Each trip is replayed as
``railseg replay`` does (the scan network as pole detector), with every good GNSS fix and with
the first only (``--gnss all`` / ``first``), twice: with every scan's scene counted in full
(``measure.scene_full_m: 0``, the default) and with the scene weighed by the scan's motion
(``measure.scene_full_m`` from ``--scene-full-m``). Printed per trip: the along-track ATE RMSE
(m) and the share of scans on the correct track, before -> after.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bench.quality.odometry import standing_parser, standing_trip
from railseg.localization.config import LocalizationConfig
from railseg.localization.measure import MeasureConfig
from railseg.localization.replay import replay


def configs(full_m: float) -> dict[str, LocalizationConfig]:
    """Every scan's scene counted in full, and weighed by the motion from ``full_m``."""
    before, after = MeasureConfig(scene_full_m=0.0), MeasureConfig(scene_full_m=full_m)
    return {
        "before": LocalizationConfig(measure=before),
        "after": LocalizationConfig(measure=after),
    }


def run(trip: Path, out: Path, cfg: LocalizationConfig, gnss: str) -> tuple[float, float]:
    m = replay(trip, out, cfg=cfg, progress=False, gnss=gnss).metrics
    return float(m["ate_along"]["rmse"]), float(m["on_correct_track"])


def cell(before: tuple[float, float], after: tuple[float, float]) -> str:
    return (
        f"{before[0]:.2f} -> **{after[0]:.2f}** m ({100 * before[1]:.0f} -> {100 * after[1]:.0f} %)"
    )


def main() -> None:
    ap = standing_parser(__doc__, 49400, "localization_standing.md")
    ap.add_argument("--scene-full-m", type=float, default=1.0)
    a = ap.parse_args()
    rows, res = [], {"all": [], "first": []}
    for sensor in a.presets:
        trip, seed, speed = standing_trip(a.work, sensor, a.base, a.duration)
        cells = []
        for gnss in ("all", "first"):
            got = {
                k: run(trip, a.work / f"r_{sensor}_{gnss}_{k}", cfg, gnss)
                for k, cfg in configs(a.scene_full_m).items()
            }
            res[gnss].append((got["before"], got["after"]))
            cells.append(cell(got["before"], got["after"]))
        rows.append(
            f"| {sensor} | {seed} | {speed['distance_m']:.0f} m | {speed['v_max_kmh']:.0f} km/h "
            f"| {cells[0]} | {cells[1]} |"
        )
        print(rows[-1], flush=True)
    means = [
        cell(*(tuple(np.mean([r[i] for r in res[g]], axis=0)) for i in (0, 1)))
        for g in ("all", "first")
    ]
    text = (
        "# Standing starts on every sensor preset (`python -m bench.quality.standing`)\n\n"
        f"Command: `python -m bench.quality.standing --work W --duration {a.duration:g} "
        f"--base {a.base} --scene-full-m {a.scene_full_m:g}`. Each trip starts at a standstill. "
        "Along-track ATE RMSE (m) and the share of scans on the correct track, every scan's "
        f"scene counted in full (`measure.scene_full_m: 0`) -> weighed by the motion "
        f"(`measure.scene_full_m: {a.scene_full_m:g}`); the scan network as pole detector, "
        "filter seed 0.\n\n"
        "| preset | seed | distance | top speed | every fix | first fix only |\n"
        "|---|---|---|---|---|---|\n" + "\n".join(rows) + f"\n| mean | | | | {means[0]} "
        f"| {means[1]} |\n"
    )
    a.out.write_text(text)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
