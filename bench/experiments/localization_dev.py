"""Development runs of the rail filter on recorded sensing: many settings, seconds each.

    python -m bench.experiments.localization_dev record --work W TRIP_DIR [TRIP_DIR ...]
    python -m bench.experiments.localization_dev rerun --work W [--set filter.a0_m=0.02 ...] \
        [--seeds 0 1 2] [--flip none across along both] [--scans N] [--gnss all first]

``record`` replays each trip once (the scan network as pole detector, as ``railseg replay``
does) and keeps what every scan's sensing gave the filter (odometry step, detections, the
neighbour tracks and the bend seen: :class:`railseg.localization.filterloop.Sensed`) in
``W/<trip>.pkl``. ``rerun`` runs only the filter side again
(:class:`~railseg.localization.filterloop.FilterLoop`, set up by ``trip_loop``) on those
records, with settings changed by ``--set`` (dotted names under ``localization``) and several
filter seeds; the sensing stays as recorded (the ICP guess and deskew of the record's own
filter; close, not bit for bit, to a full replay with the new settings). ``--flip`` adds copies
of each trip whose GNSS errors (fix minus truth, in the truth's track frame) are mirrored across
the track, along it, or both: the same error statistics, other errors. Prints the along-track
ATE RMSE (m) and the share of scans on the correct track per trip and flip (mean over seeds) and
their mean. ``--gnss first`` gives the filter the first good fix only and the LiDAR's start
speed, as ``railseg replay --gnss first`` does (the sensing stays the record's, made with every
fix).

Never run it on the held-out trips of ``bench.quality.localization`` (seeds 104, 107, 203, 208).
"""

from __future__ import annotations

import argparse
import pickle
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from railseg.localization.config import LocalizationConfig
from railseg.localization.filterloop import FilterLoop, trip_loop, trip_priors
from railseg.localization.mcl import RailMcl
from railseg.localization.railmap import RailMap
from railseg.localization.replay import replay, truth_of
from railseg.localization.replay_inputs import lidar_speed
from railseg.localization.scoring import on_track
from railseg.localization.trajectory import trajectory_metrics
from railseg.localization.trip_io import read_trip

HELD_OUT = {"many104", "many107", "few203", "few208"}


def record(work: Path, trips: list[Path], pairs: list[str] | None = None) -> None:
    work.mkdir(parents=True, exist_ok=True)
    cfg = settings(pairs or [])
    for trip in trips:
        if trip.name in HELD_OUT:
            sys.exit(f"{trip}: a held-out trip of bench.quality.localization; not for development")
        res = replay(trip, work / f"r_{trip.name}", cfg=cfg, progress=False, keep_inputs=True)
        m = res.metrics
        with open(work / f"{trip.name}.pkl", "wb") as f:
            pickle.dump({"trip": str(trip), "inputs": res.inputs}, f)
        print(
            f"{trip.name}: ATE {m['ate_along']['rmse']:.2f} m, on track "
            f"{100 * m['on_correct_track']:.1f} %",
            flush=True,
        )


def settings(pairs: list[str]) -> LocalizationConfig:
    data = LocalizationConfig().model_dump()
    for pair in pairs:
        key, _, value = pair.partition("=")
        *path, last = key.split(".")
        node = data
        for p in path:
            node = node[p]
        if last not in node:
            sys.exit(f"--set {pair}: no setting {key}")
        node[last] = yaml.safe_load(value)
    return LocalizationConfig.model_validate(data)


def flipped(
    fxy: np.ndarray, ft: np.ndarray, times: np.ndarray, gt: np.ndarray, yaw: np.ndarray, how: str
) -> np.ndarray:
    """The fixes with their errors mirrored across and/or along the truth's track."""
    if how == "none":
        return fxy
    tx, ty = np.interp(ft, times, gt[:, 0]), np.interp(ft, times, gt[:, 1])
    h = np.interp(ft, times, np.unwrap(yaw))
    e = fxy - np.column_stack([tx, ty])
    c, s = np.cos(h), np.sin(h)
    along, across = c * e[:, 0] + s * e[:, 1], -s * e[:, 0] + c * e[:, 1]
    if how in ("across", "both"):
        across = -across
    if how in ("along", "both"):
        along = -along
    return np.column_stack([tx + c * along - s * across, ty + s * along + c * across])


@dataclass
class Prepared:
    """What every re-run of one record shares: read once, not once per seed and flip."""

    inputs: list
    rmap: RailMap
    times: np.ndarray  # the first ``scans`` scans' times
    fixes: tuple[np.ndarray, np.ndarray, np.ndarray]  # good fixes: t, xy, std
    all_times: np.ndarray
    gt_xyz: np.ndarray
    gt_yaw: np.ndarray
    lidar_speed: float  # the start speed of --gnss first (m/s)


def prepare(rec: dict, cfg: LocalizationConfig, scans: int | None) -> Prepared:
    trip = read_trip(rec["trip"])
    rmap = RailMap.from_osm(trip.map_path, trip.frame, cfg.railmap)
    g = trip.gnss
    good = g.std <= cfg.measure.gnss_max_std_m
    gt_xyz, gt_yaw, _ = truth_of(trip, rmap, cfg)
    s = min(len(trip), scans or len(trip))
    period = trip_priors(trip.times, g.t[good], g.xy[good])[0]
    return Prepared(
        rec["inputs"],
        rmap,
        trip.times[:s],
        (g.t[good], g.xy[good], g.std[good]),
        trip.times,
        gt_xyz,
        gt_yaw,
        lidar_speed(trip, cfg.odometry, period),
    )


def rerun_one(
    p: Prepared, cfg: LocalizationConfig, seed: int, how: str, gnss: str = "all"
) -> tuple[float, float]:
    s = len(p.times)
    ft, fxy, fstd = p.fixes
    fxy = flipped(fxy, ft, p.all_times, p.gt_xyz, p.gt_yaw, how)
    mcl = RailMcl(p.rmap, cfg.filter, cfg.measure, seed, cfg.tracks_seen, cfg.bend)
    if gnss == "first":
        period = trip_priors(p.times, ft, fxy)[0]
        loop = FilterLoop(mcl, cfg, period, p.lidar_speed)
        loop.add_fixes(ft[:1], fxy[:1], fstd[:1])
        loop.start()
    else:
        loop = trip_loop(mcl, cfg, p.times, (ft, fxy, fstd))
    for k in range(s):
        loop.step(p.times[k], p.inputs[k])
    xyz = np.column_stack([loop.xy, p.gt_xyz[:s, 2]])
    ate = trajectory_metrics(xyz, p.gt_xyz[:s], p.gt_yaw[:s])["ate_along"]["rmse"]
    ok = on_track(p.rmap, loop.edges, p.gt_xyz[:s, :2], cfg.evaluation.track_tolerance_m)
    return float(ate), float(ok.mean())


def rerun(
    work: Path,
    pairs: list[str],
    seeds: list[int],
    flips: list[str],
    scans: int | None,
    gnss: str = "all",
) -> None:
    cfg = settings(pairs)
    recs = sorted(work.glob("*.pkl"))
    if not recs:
        sys.exit(f"{work}: no records; run 'record' first")
    names, ates, oks = [], [], []
    for path in recs:
        with open(path, "rb") as f:
            prep = prepare(pickle.load(f), cfg, scans)
        for how in flips:
            runs = [rerun_one(prep, cfg, seed, how, gnss) for seed in seeds]
            names.append(path.stem + ("" if how == "none" else f"/{how}"))
            ates.append(np.mean([a for a, _ in runs]))
            oks.append(np.mean([o for _, o in runs]))
            print(f"{names[-1]}: ATE {ates[-1]:.2f} m, on track {100 * oks[-1]:.1f} %", flush=True)
    print(f"settings: {' '.join(pairs) or 'defaults'}; seeds {seeds}; --gnss {gnss}")
    print("| | " + " | ".join(names) + " | mean |")
    print("|---" * (len(names) + 2) + "|")
    print("| ATE | " + " | ".join(f"{a:.2f}" for a in ates) + f" | **{np.mean(ates):.2f}** |")
    print(
        "| on track % | "
        + " | ".join(f"{100 * o:.1f}" for o in oks)
        + f" | **{100 * np.mean(oks):.1f}** |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("--work", type=Path, required=True)
    r.add_argument("trips", type=Path, nargs="+")
    r.add_argument("--set", dest="pairs", nargs="*", default=[])
    q = sub.add_parser("rerun")
    q.add_argument("--work", type=Path, required=True)
    q.add_argument("--set", dest="pairs", nargs="*", default=[])
    q.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2])
    q.add_argument(
        "--flip", nargs="*", default=["none"], choices=["none", "across", "along", "both"]
    )
    q.add_argument("--scans", type=int, default=None)
    q.add_argument("--gnss", choices=["all", "first"], default="all")
    a = ap.parse_args()
    if a.cmd == "record":
        record(a.work, a.trips, a.pairs)
    else:
        rerun(a.work, a.pairs, a.seeds, a.flip, a.scans, a.gnss)


if __name__ == "__main__":
    main()
