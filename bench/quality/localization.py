"""Localization benchmark: replays of synthetic trips, in the layout of the seed's Table I.

    python -m bench.quality.localization --work /tmp/locbench --many 104:150 107:150 \
        --few 203:150 208:150 [--scans N] [--variants --variant-start 300 --variant-scans 800] \
        [--gnss all first] [--config YAML] [--out bench/results/x.md]

Trips (``SEED`` or ``SEED:DURATION`` seconds, default ``--duration``) are written with
``python -m synthetic trip`` (seeds never used for tuning) unless they are already in
``--work``. Each is replayed with the scan network as pole detector, as ``railseg replay`` does
(the shipped model or ``--model``; ``--landmarks classical``: the classical detector);
``--variants`` adds, on the first
``many`` trip: a 60 s GNSS outage, a map with 10 % of the masts missing and the rest 0.3 m off,
a first fix 30 m off; and on the first ``many`` and every ``few`` trip a first fix on the parallel
track (the true position moved by the track distance), that fix with an initial spread of 2 m
so that every particle starts on the wrong track (``parallel-locked``), and the same without
parallel-track hops. ``--scans`` replays only the first N scans of every trip (a folder of
links), ``--variant-scans`` of each variant, from scan ``--variant-start`` (a start at speed,
not at a standstill). ``--gnss all first`` replays every trip under each setting of
``railseg replay --gnss`` (every good fix, or the first only as seed 001) and adds a table of
both side by side (the variants run under the first setting named). Times per scan are
wall-clock on this machine; every row notes the 1-minute load average before and after its run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from bench.paths import RESULTS, ROOT
from railseg.config import load_settings
from railseg.localization.config import LocalizationConfig
from railseg.localization.frame import read_frame
from railseg.localization.railmap import RailMap
from railseg.localization.replay import replay
from railseg.localization.scoring import on_track


def make_trip(work: Path, seed: int, poles: str, duration: float) -> Path:
    out = work / f"{poles}{seed}"
    if not (out / "trip.json").is_file():
        cmd = [sys.executable, "-m", "synthetic", "trip", str(out), "--seed", str(seed)]
        cmd += ["--duration", str(duration), "--poles", poles, "--no-progress", "--overwrite"]
        subprocess.run(cmd, check=True, cwd=ROOT)
    return out


def linked_copy(src: Path, dst: Path, scans: int | None = None, start: int = 0) -> Path:
    """A trip folder of links to ``src``'s files: ``scans`` scans (all) from scan ``start``; the
    GNSS rows from the last fix at or before the first scan's time."""
    if dst.exists():
        shutil.rmtree(dst)
    (dst / "velodyne").mkdir(parents=True)
    bins = sorted((src / "velodyne").glob("*.bin"))
    bins = bins[start : None if scans is None else start + scans]
    for b in bins:
        (dst / "velodyne" / b.name).symlink_to(b)
    n = len(bins)
    for name in ("times.txt", "poses.txt"):
        lines = (src / name).read_text().splitlines()[start : start + n]
        (dst / name).write_text("\n".join(lines) + "\n")
    for name in ("frame.json", "map.osm", "trip.json"):
        shutil.copy(src / name, dst / name)
    rows = (src / "gnss.csv").read_text().splitlines()
    t0 = float((dst / "times.txt").read_text().split()[0])
    first = max([1] + [i for i, r in enumerate(rows[1:], 1) if float(r.split(",")[0]) <= t0])
    (dst / "gnss.csv").write_text("\n".join([rows[0], *rows[first:]]) + "\n")
    return dst


def gnss_outage(trip: Path, t0: float, t1: float) -> None:
    lines = (trip / "gnss.csv").read_text().splitlines()
    keep = [lines[0]] + [ln for ln in lines[1:] if not t0 <= float(ln.split(",")[0]) < t1]
    (trip / "gnss.csv").write_text("\n".join(keep) + "\n")


def shift_first_fix(
    trip: Path, dxy: np.ndarray, truth: Path | None = None, max_std: float = 3.0
) -> None:
    """Move the first fix the filter starts from (std_m <= ``max_std``) by ``dxy`` (m): from
    where it is, or with ``truth`` (a trip with poses.txt and times.txt) from the true
    position at the fix's time, so that its own error does not matter."""
    frame = read_frame(trip / "frame.json")
    lines = (trip / "gnss.csv").read_text().splitlines()
    i = next(i for i, ln in enumerate(lines[1:], 1) if float(ln.split(",")[4]) <= max_std)
    t, lat, lon, alt, std = lines[i].split(",")
    xy = frame.to_local(np.array([float(lon)]), np.array([float(lat)]))[0]
    if truth is not None:
        p = np.loadtxt(truth / "poses.txt").reshape(-1, 3, 4)[:, :2, 3]
        tt = np.loadtxt(truth / "times.txt")
        xy = np.array([np.interp(float(t), tt, p[:, 0]), np.interp(float(t), tt, p[:, 1])])
    lo, la = frame.to_wgs84((xy + dxy)[None])
    lines[i] = f"{t},{la[0]:.9f},{lo[0]:.9f},{alt},{std}"
    (trip / "gnss.csv").write_text("\n".join(lines) + "\n")


def degrade_masts(trip: Path, rng: np.random.Generator, missing: float, off_m: float) -> None:
    text = (trip / "map.osm").read_text()
    frame = read_frame(trip / "frame.json")
    pat = re.compile(
        r'<node id="(\d+)"([^>]*) lat="([-\d.]+)" lon="([-\d.]+)">(\s*<tag k="power" '
        r'v="catenary_mast"/>\s*)</node>'
    )

    def edit(m: re.Match) -> str:
        if rng.random() < missing:
            return ""
        xy = frame.to_local(np.array([float(m[4])]), np.array([float(m[3])]))[0]
        a = rng.uniform(0, 2 * np.pi)
        lo, la = frame.to_wgs84((xy + off_m * np.array([np.cos(a), np.sin(a)]))[None])
        return f'<node id="{m[1]}"{m[2]} lat="{la[0]:.9f}" lon="{lo[0]:.9f}">{m[5]}</node>'

    new, n = pat.subn(edit, text)
    if n == 0:
        raise SystemExit("no catenary_mast nodes found in map.osm: the pattern needs updating")
    (trip / "map.osm").write_text(new)


def recovery(res_dir: Path, trip: Path, ok_m: float = 2.0) -> list[str]:
    """Travel (m) and time (s) until the 2D error stays below ``ok_m``, and until the estimate
    stays on the correct track (scoring's criterion)."""
    est = np.loadtxt(res_dir / "estimate.tum")[:, :3]
    gt = np.loadtxt(res_dir / "groundtruth.tum")[:, 1:3]
    edge = np.loadtxt(res_dir / "confidence.csv", delimiter=",", skiprows=1)[:, 3].astype(int)
    tol = LocalizationConfig().evaluation.track_tolerance_m
    good = on_track(RailMap.for_trip(trip), edge, gt, tol)
    travel = np.r_[0.0, np.cumsum(np.hypot(*np.diff(gt, axis=0).T))]
    out = []
    for what, bad in (
        ("error < 2 m", np.flatnonzero(np.hypot(*(est[:, 1:] - gt).T) > ok_m)),
        ("on the correct track", np.flatnonzero(~good)),
    ):
        if len(bad) and bad[-1] == len(gt) - 1:
            out.append(f"{what}: never")
        else:
            k = bad[-1] + 1 if len(bad) else 0
            out.append(f"{what} after {travel[k]:.0f} m ({est[k, 0] - est[0, 0]:.1f} s)")
    return out


def parallel_offset(trip: Path) -> np.ndarray | None:
    """The move (2,) of the train's first position onto the track beside it, or None."""
    meta = json.loads((trip / "trip.json").read_text())
    gap = float(meta["network"].get("track_distance_m", 4.5))
    gt = np.loadtxt(trip / "poses.txt", ndmin=2)[0].reshape(3, 4)
    left = np.array([-gt[1, 0], gt[0, 0]])
    rmap = RailMap.for_trip(trip)
    way = np.array([e.way_id for e in rmap.edges])
    e0 = rmap.nearest(gt[:2, 3][None])[0][0]
    for side in (1.0, -1.0):
        e, _, d, _ = rmap.nearest((gt[:2, 3] + side * gap * left)[None])
        if d[0] < 1.0 and way[e[0]] != way[e0]:
            return side * gap * left
    return None


#: pole detector of every replay (``--landmarks``, ``--model``) and the GNSS setting of the
#: variants (the first ``--gnss``)
DETECTOR: dict[str, str | None] = {"landmarks": "net", "model": None, "gnss": "all"}


def run(trip: Path, out: Path, cfg: LocalizationConfig, seed: int = 0, gnss: str = "") -> dict:
    load0 = os.getloadavg()[0]
    m = replay(
        trip,
        out,
        landmarks=DETECTOR["landmarks"],
        model=DETECTOR["model"],
        cfg=cfg,
        seed=seed,
        progress=False,
        gnss=gnss or DETECTOR["gnss"],
    ).metrics
    m["load"] = (load0, os.getloadavg()[0])
    print(
        f"{trip.name} -> {out.name} (--gnss {m['gnss']}): ATE {m['ate_along']['rmse']:.2f} m, "
        f"on track {100 * m['on_correct_track']:.1f} %, RTF {m['real_time_factor']:.2f}"
        f" (CPU {m['real_time_factor_cpu']:.2f}), load {m['load'][0]:.1f}-{m['load'][1]:.1f}",
        flush=True,
    )
    return m


def _row(name: str, poles: str, m: dict, note: str = "") -> str:
    a, r = m["ate_along"], m["rte_along"]
    t = m["time_per_scan_s"]
    cells = [
        poles,
        name,
        f"{m['length_m'] / 1000:.1f} km",
        *(f"{a[k]:.2f}" for k in ("rmse", "mean", "median", "std")),
        *(f"{r[k]:.2f}" for k in ("rmse", "mean", "median", "std")),
        f"{m['cross_track']['rmse']:.2f}",
        f"{100 * m['on_correct_track']:.1f}",
        f"{1000 * t['landmarks']:.0f} / {1000 * t['odometry']:.0f} / {1000 * t['filter']:.0f}",
        f"{m['real_time_factor']:.2f} / {m['real_time_factor_cpu']:.2f}",
        "{:.1f}-{:.1f}".format(*m["load"]),
        note,
    ]
    return "| " + " | ".join(cells) + " |"


HEADER = (
    "| #Poles | Trip | Length | ATE RMSE | ATE mean | ATE median | ATE std | RTE RMSE | RTE mean "
    "| RTE median | RTE std | cross RMSE | on track % | ms/scan seg / odo / filter "
    "| RTF wall / CPU | load | note |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
)


SIDE_HEADER = (
    "| #Poles | Trip | Length | ATE along RMSE all / first | max error all / first "
    "| on track % all / first | NEES along all / first | within 2 spreads % all / first "
    "| odometry drift % all / first | RTF wall all / first | GNSS fixes given all / first |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|"
)


def _side(name: str, poles: str, ms: dict[str, dict]) -> str:
    """One trip under ``--gnss all`` and ``first`` side by side."""
    a, f = ms["all"], ms["first"]

    def pair(key: str, fmt: str, scale: float = 1.0) -> str:
        return " / ".join(fmt.format(scale * m[key]) for m in (a, f))

    cells = [
        poles,
        name,
        f"{a['length_m'] / 1000:.1f} km",
        " / ".join(f"{m['ate_along']['rmse']:.2f}" for m in (a, f)),
        pair("max_error_m", "{:.2f}"),
        pair("on_correct_track", "{:.1f}", 100.0),
        " / ".join(f"{m['consistency']['nees_mean']:.2f}" for m in (a, f)),
        " / ".join(f"{100 * m['consistency']['within_2_sigma']:.1f}" for m in (a, f)),
        " / ".join(f"{m['odometry']['drift_pct']:+.2f}" for m in (a, f)),
        pair("real_time_factor", "{:.2f}"),
        " / ".join(str(m["counts"]["gnss_fixes_given"]) for m in (a, f)),
    ]
    return "| " + " | ".join(cells) + " |"


def _spec(text: str) -> tuple[int, float | None]:
    seed, _, dur = text.partition(":")
    return int(seed), float(dur) if dur else None


def variants(
    first: Path,
    few: list[Path],
    work: Path,
    scans: int | None,
    start: int,
    cfg: LocalizationConfig,
    rows: list[str],
    extra: list[str],
) -> None:
    """The robustness rows on the first ``many`` trip from scan ``start`` (module docstring);
    the parallel-track starts also on every ``few`` trip, and without hops."""
    rng = np.random.default_rng(7)
    v = linked_copy(first, work / "v_outage", scans, start)
    t0 = float((v / "times.txt").read_text().split()[0])
    gnss_outage(v, t0 + 10.0, t0 + 70.0)
    rows.append(_row("outage", "Many", run(v, work / "r_outage", cfg), "GNSS off 10-70 s"))
    v = linked_copy(first, work / "v_masts", scans, start)
    degrade_masts(v, rng, 0.10, 0.3)
    rows.append(_row("masts", "Many", run(v, work / "r_masts", cfg), "10 % missing, 0.3 m"))
    gt = np.loadtxt(v / "poses.txt")[0].reshape(3, 4)
    locked = cfg.model_copy(deep=True)
    locked.filter.init_radius_m = 2.0  # every particle starts on the parallel track
    no_hops = locked.model_copy(deep=True)
    no_hops.filter.hop_fraction = 0.0
    cases = [("fix30", "Many", first, 30.0 * gt[:2, 0], cfg)]
    for poles, trip in [("Many", first)] + [("Few", t) for t in few]:
        side = parallel_offset(linked_copy(trip, work / "v_p", 1, start))
        if side is None:
            extra.append(f"- parallel ({trip.name}): no track beside the train at the start")
            continue
        cases += [
            ("parallel", poles, trip, side, cfg),
            ("parallel-locked", poles, trip, side, locked),
            ("locked, no hops", poles, trip, side, no_hops),
        ]
    for name, poles, trip, d, c in cases:
        tag = f"{name}_{trip.name}".replace(" ", "").replace(",", "")
        v = linked_copy(trip, work / f"v_{tag}", scans, start)
        shift_first_fix(v, d, None if name == "fix30" else trip)  # on the parallel track itself
        m = run(v, work / f"r_{tag}", c)
        note = "; ".join(recovery(work / f"r_{tag}", v))
        rows.append(_row(f"{name} ({trip.name})", poles, m, note))
        extra.append(
            f"- {name} ({trip.name}): first fix moved by {np.hypot(*d):.1f} m (initial "
            f"spread {c.filter.init_radius_m:g} m, hops {c.filter.hop_fraction:g}); "
            f"{note}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, required=True)
    ap.add_argument("--many", type=_spec, nargs="*", default=[(101, None)])
    ap.add_argument("--few", type=_spec, nargs="*", default=[(201, None)])
    ap.add_argument("--duration", type=float, default=130.0, help="seconds, unless SEED:DURATION")
    ap.add_argument("--scans", type=int, default=None)
    ap.add_argument("--variants", action="store_true")
    ap.add_argument("--variant-scans", type=int, default=None, help="scans of each variant run")
    ap.add_argument("--variant-start", type=int, default=0, help="first scan of each variant")
    ap.add_argument("--config", type=Path, default=None, help="settings YAML (railseg's)")
    ap.add_argument("--landmarks", choices=["classical", "net"], default="net")
    ap.add_argument("--model", default=None, help="scan ONNX model (--landmarks net)")
    ap.add_argument(
        "--gnss",
        nargs="+",
        choices=["all", "first"],
        default=["all"],
        help="railseg replay --gnss settings to run every trip under (all first: side by side)",
    )
    ap.add_argument("--out", type=Path, default=RESULTS / "localization.md")
    args = ap.parse_args()
    cfg = load_settings(args.config).localization
    DETECTOR.update(landmarks=args.landmarks, model=args.model, gnss=args.gnss[0])
    args.work.mkdir(parents=True, exist_ok=True)
    rows, extra, side = [], [], []
    trips = [("many", *s) for s in args.many] + [("few", *s) for s in args.few]
    made: dict[str, list[Path]] = {"many": [], "few": []}
    for poles, seed, dur in trips:
        src = make_trip(args.work, seed, poles, dur or args.duration)
        trip = linked_copy(src, args.work / f"run_{poles}{seed}", args.scans)
        made[poles].append(src)
        ms = {}
        for g in dict.fromkeys(args.gnss):
            res = args.work / f"res_{poles}{seed}{'' if g == 'all' else '_' + g}"
            ms[g] = run(trip, res, cfg, gnss=g)
            note = "" if args.gnss == ["all"] else f"--gnss {g}"
            rows.append(_row(f"seed {seed}", poles.capitalize(), ms[g], note))
            (res / "trip").write_text(str(src))
        if len(ms) == 2:
            side.append(_side(f"seed {seed}", poles.capitalize(), ms))
    if args.variants and made["many"]:
        vs = args.variant_scans or args.scans
        variants(made["many"][0], made["few"], args.work, vs, args.variant_start, cfg, rows, extra)
    text = [
        "# Localization benchmark (`python -m bench.quality.localization`)",
        "",
        "All errors along the track (m), as in the seed's Table I; cross-track RMSE, share "
        "of scans on the correct track, wall time per scan (segmentation / odometry / "
        "filter), real-time factor at 10 Hz on this 2-core machine by wall clock and by "
        "the process's CPU time, and the 1-minute load average before and after each run.",
        "",
        f"Command: `python -m bench.quality.localization {' '.join(sys.argv[1:])}`",
        "",
        HEADER,
        *rows,
        "",
        *extra,
        "",
    ]
    if side:
        text += [
            "`--gnss all` (every good fix) beside `--gnss first` (the first good fix only, "
            "then LiDAR odometry and the map's poles, as seed 001):",
            "",
            SIDE_HEADER,
            *side,
            "",
        ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(text))
    print("\n".join(text))


if __name__ == "__main__":
    main()
