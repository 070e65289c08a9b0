"""Localization benchmark: replays of synthetic trips, in the layout of the seed's Table I.

    python bench/localization.py --work /tmp/locbench --many 101 102 --few 201 202 \
        --duration 130 [--scans N] [--variants] [--out bench/results/localization.md]

Trips are written with ``python -m synthetic trip`` (seeds never used for tuning) unless they
are already in ``--work``. Each is replayed with the classical detector; ``--variants`` adds, on
the first ``many`` trip: a 60 s GNSS outage, a map with 10 % of the masts missing and the rest
0.3 m off, a first fix 30 m off, and one on the parallel track. ``--scans`` replays only the
first N scans of every trip (a folder of links), ``--variant-scans`` of each variant. Times per
scan are wall-clock on this machine.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from railseg.localization.frame import read_frame  # noqa: E402
from railseg.localization.replay import replay  # noqa: E402


def make_trip(work: Path, seed: int, poles: str, duration: float) -> Path:
    out = work / f"{poles}{seed}"
    if not (out / "trip.json").is_file():
        cmd = [sys.executable, "-m", "synthetic", "trip", str(out), "--seed", str(seed),
               "--duration", str(duration), "--poles", poles, "--no-progress",
               "--overwrite"]  # fmt: skip
        subprocess.run(cmd, check=True, cwd=ROOT)
    return out


def linked_copy(src: Path, dst: Path, scans: int | None = None) -> Path:
    """A trip folder of links to ``src``'s files (the first ``scans`` scans only)."""
    if dst.exists():
        shutil.rmtree(dst)
    (dst / "velodyne").mkdir(parents=True)
    bins = sorted((src / "velodyne").glob("*.bin"))[:scans]
    for b in bins:
        (dst / "velodyne" / b.name).symlink_to(b)
    n = len(bins)
    for name in ("times.txt", "poses.txt"):
        lines = (src / name).read_text().splitlines()[:n]
        (dst / name).write_text("\n".join(lines) + "\n")
    for name in ("gnss.csv", "frame.json", "map.osm", "trip.json"):
        shutil.copy(src / name, dst / name)
    return dst


def gnss_outage(trip: Path, t0: float, t1: float) -> None:
    lines = (trip / "gnss.csv").read_text().splitlines()
    keep = [lines[0]] + [ln for ln in lines[1:] if not t0 <= float(ln.split(",")[0]) < t1]
    (trip / "gnss.csv").write_text("\n".join(keep) + "\n")


def shift_first_fix(trip: Path, dxy: np.ndarray) -> None:
    frame = read_frame(trip / "frame.json")
    lines = (trip / "gnss.csv").read_text().splitlines()
    t, lat, lon, alt, std = lines[1].split(",")
    xy = frame.to_local(np.array([float(lon)]), np.array([float(lat)]))[0] + dxy
    lo, la = frame.to_wgs84(xy[None])
    lines[1] = f"{t},{la[0]:.9f},{lo[0]:.9f},{alt},{std}"
    (trip / "gnss.csv").write_text("\n".join(lines) + "\n")


def degrade_masts(trip: Path, rng: np.random.Generator, missing: float, off_m: float) -> None:
    text = (trip / "map.osm").read_text()
    frame = read_frame(trip / "frame.json")
    pat = re.compile(r'<node id="(\d+)"([^>]*) lat="([-\d.]+)" lon="([-\d.]+)">(\s*<tag k="power" '
                     r'v="catenary_mast"/>\s*)</node>')  # fmt: skip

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


def recovery_m(res_dir: Path, trip: Path, ok_m: float = 2.0) -> float | None:
    """Travel (m) until the 2D error stays below ``ok_m``; None if it never does."""
    est = np.loadtxt(res_dir / "estimate.tum")[:, 1:3]
    gt = np.loadtxt(res_dir / "groundtruth.tum")[:, 1:3]
    bad = np.flatnonzero(np.hypot(*(est - gt).T) > ok_m)
    travel = np.r_[0.0, np.cumsum(np.hypot(*np.diff(gt, axis=0).T))]
    if len(bad) == 0:
        return 0.0
    if bad[-1] == len(gt) - 1:
        return None
    return float(travel[bad[-1] + 1])


def run(trip: Path, out: Path, seed: int = 0) -> dict:
    res = replay(trip, out, seed=seed, progress=False)
    m = res.metrics
    print(f"{trip.name} -> {out.name}: ATE {m['ate_along']['rmse']:.2f} m, "
          f"on track {100 * m['on_correct_track']:.1f} %, RTF {m['real_time_factor']:.2f}"
          f" (CPU {m['real_time_factor_cpu']:.2f})",
          flush=True)  # fmt: skip
    return m


def _row(name: str, poles: str, m: dict, note: str = "") -> str:
    a, r = m["ate_along"], m["rte_along"]
    t = m["time_per_scan_s"]
    cells = [poles, name, f"{m['length_m'] / 1000:.1f} km",
             *(f"{a[k]:.2f}" for k in ("rmse", "mean", "median", "std")),
             *(f"{r[k]:.2f}" for k in ("rmse", "mean", "median", "std")),
             f"{m['cross_track']['rmse']:.2f}", f"{100 * m['on_correct_track']:.1f}",
             f"{1000 * t['landmarks']:.0f} / {1000 * t['odometry']:.0f} / {1000 * t['filter']:.0f}",
             f"{m['real_time_factor']:.2f} / {m['real_time_factor_cpu']:.2f}", note]  # fmt: skip
    return "| " + " | ".join(cells) + " |"


HEADER = (
    "| #Poles | Trip | Length | ATE RMSE | ATE mean | ATE median | ATE std | RTE RMSE | RTE mean "
    "| RTE median | RTE std | cross RMSE | on track % | ms/scan seg / odo / filter "
    "| RTF wall / CPU | note |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, required=True)
    ap.add_argument("--many", type=int, nargs="*", default=[101])
    ap.add_argument("--few", type=int, nargs="*", default=[201])
    ap.add_argument("--duration", type=float, default=130.0)
    ap.add_argument("--scans", type=int, default=None)
    ap.add_argument("--variants", action="store_true")
    ap.add_argument("--variant-scans", type=int, default=None, help="scans of each variant run")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "localization.md")
    args = ap.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    rows, extra = [], []
    trips = [("many", s) for s in args.many] + [("few", s) for s in args.few]
    first_many, vs = None, args.variant_scans or args.scans
    for poles, seed in trips:
        src = make_trip(args.work, seed, poles, args.duration)
        trip = linked_copy(src, args.work / f"run_{poles}{seed}", args.scans)
        first_many = first_many or (trip if poles == "many" else None)
        m = run(trip, args.work / f"res_{poles}{seed}")
        rows.append(_row(f"seed {seed}", poles.capitalize(), m))
        (args.work / f"res_{poles}{seed}" / "trip").write_text(str(src))
    if args.variants and first_many is not None:
        rng = np.random.default_rng(7)
        v = linked_copy(first_many, args.work / "v_outage", vs)
        gnss_outage(v, 10.0, 70.0)
        rows.append(_row("outage", "Many", run(v, args.work / "r_outage"), "GNSS off 10-70 s"))
        v = linked_copy(first_many, args.work / "v_masts", vs)
        degrade_masts(v, rng, 0.10, 0.3)
        rows.append(_row("masts", "Many", run(v, args.work / "r_masts"), "10 % missing, 0.3 m"))
        meta = json.loads((first_many / "trip.json").read_text())
        track_gap = float(meta["network"].get("track_distance_m", 4.5))
        gt = np.loadtxt(first_many / "poses.txt")[0].reshape(3, 4)
        fwd, left = gt[:2, 0], np.array([-gt[1, 0], gt[0, 0]])
        for name, d in (("fix30", 30.0 * fwd), ("parallel", track_gap * left)):
            v = linked_copy(first_many, args.work / f"v_{name}", vs)
            shift_first_fix(v, d)
            m = run(v, args.work / f"r_{name}")
            rec = recovery_m(args.work / f"r_{name}", v)
            note = "never" if rec is None else f"recovered after {rec:.0f} m"
            rows.append(_row(name, "Many", m, note))
            extra.append(f"- {name}: first fix moved by {np.hypot(*d):.1f} m; {note}")
    text = ["# Localization benchmark (bench/localization.py)", "",
            "All errors along the track (m), as in the seed's Table I; cross-track RMSE, share "
            "of scans on the correct track, wall time per scan (segmentation / odometry / "
            "filter) and real-time factor at 10 Hz on this 2-core machine, by wall clock "
            "(the machine is shared with other jobs) and by the process's CPU time.", "",
            f"Command: `python bench/localization.py {' '.join(sys.argv[1:])}`", "",
            HEADER, *rows, "", *extra, ""]  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(text))
    print("\n".join(text))


if __name__ == "__main__":
    main()
