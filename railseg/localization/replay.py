"""Replay a trip folder through odometry, landmarks and the rail filter; score it and write it.

``replay(trip_dir, out_dir, ...)`` runs four stages:

1. reading and checking (:func:`prepare`): the outputs apart from every input
   (:func:`railseg.io.atomic_dir.check_outside`, before anything is read), the trip in
   the layout of docs/architecture.md (:mod:`railseg.localization.trip_io`), the map, the
   first GNSS fixes against it, and the pole detector (a network model is loaded and checked
   here, before the first scan);
2. the per-scan loop (:func:`.replay_loop.run_scans`): each scan read from the trip and
   given, with the fixes due by its time, to :meth:`.localizer.Localizer.step`: every good
   fix (``gnss="all"``) or the first only (``"first"``), the filter started at ``start``
   (``--start LAT,LON``) where given (:mod:`railseg.localization.replay_inputs`);
3. scoring (:mod:`railseg.localization.scoring`) against ``poses.txt``, else GNSS matched to
   the map;
4. writing, all files or none (:func:`railseg.io.atomic_dir.atomic_folder`):
   ``estimate.tum`` (local frame, one line per scan at the scan's time), ``groundtruth.tum``,
   ``confidence.csv`` (per scan the particle spread, the weight share of the estimate's track,
   its edge, and the odometry's degeneracy and forward information), ``metrics.json`` and
   ``replay.png``.

An interrupt (SIGINT, SIGTERM) becomes :class:`railseg.errors.Stopped`, whose line says
what was written: nothing before the writing stage, every output once it has begun.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railseg.classical.config import RailsConfig
from railseg.errors import Interrupted, OutputError, Stopped
from railseg.io.atomic_dir import atomic_folder, check_outside
from railseg.localization import replay_inputs as ri
from railseg.localization.config import LocalizationConfig
from railseg.localization.filterloop import FilterLoop, Sensed, trip_priors
from railseg.localization.landmarks import PoleDetector, make_detector
from railseg.localization.localizer import Localizer, detection_threads
from railseg.localization.odometry import OdometryConfig
from railseg.localization.railmap import RailMap
from railseg.localization.replay_inputs import GnssUse, truth_of
from railseg.localization.replay_loop import ScanRun, run_scans
from railseg.localization.scoring import score
from railseg.localization.sweep import choose_sweep
from railseg.localization.trajectory import write_tum
from railseg.localization.trip_io import Trip
from railseg.scans.labels import trip_inputs

#: scans read for a measured sweep when neither the settings nor the trip declare one
SWEEP_SCANS = 3
OUTPUTS = ("estimate.tum", "groundtruth.tum", "confidence.csv", "metrics.json", "replay.png")


@dataclass
class ReplayResult:
    """What a replay produced: per-scan arrays, metrics and the files written."""

    times: np.ndarray
    xyz: np.ndarray  # (S, 3) estimate
    heading: np.ndarray
    spread: np.ndarray
    mass: np.ndarray
    degenerate: np.ndarray
    metrics: dict
    files: dict[str, Path] = field(default_factory=dict)
    inputs: list[Sensed] = field(default_factory=list)  # per scan, with ``keep_inputs``


@dataclass
class Prepared:
    """A checked trip, its map, good fixes and truth, and the detector and odometry settings
    (with the sweep the trip's scans are deskewed with)."""

    trip: Trip
    rmap: RailMap
    fixes: tuple[np.ndarray, np.ndarray, np.ndarray]  # t, xy, std of the good fixes
    truth: tuple[np.ndarray, np.ndarray, str]  # :func:`truth_of`
    detector: PoleDetector
    odometry: OdometryConfig  # with the trip's sweep
    sweep_source: str = ""  # where the sweep came from (:class:`~.sweep.SweepChoice`)


def check_out_folder(out: Path, names: tuple[str, ...]) -> None:
    """OutputError before any work when ``out`` is a file, or one of its ``names`` a folder."""
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: the output folder is a file")
    for n in names:
        if (out / n).is_dir():
            raise OutputError(f"{out / n}: an output is an existing folder")


def prepare(
    trip_dir: Path,
    out: Path,
    map_path: Path | None,
    landmarks: str,
    model: Path | None,
    cfg: LocalizationConfig,
    net_threads: int | None,
    use: GnssUse | None = None,
) -> Prepared:
    """The reading and checking stage (module docstring, 1), for the fixes ``use`` gives."""
    inputs = trip_inputs(trip_dir, map_path, model)
    for dst in (out, *(out / n for n in OUTPUTS)):
        check_outside(dst, inputs, root=trip_dir)
    check_out_folder(out, OUTPUTS)
    use = use or GnssUse()
    trip = ri.read_replay_trip(trip_dir, map_path, use)
    rmap = RailMap.from_osm(trip.map_path, trip.frame, cfg.railmap)
    fixes = ri.given_fixes(trip, rmap, cfg, use)
    truth = truth_of(trip, rmap, cfg)  # before the scans: a trip without truth fails now
    detector = make_detector(landmarks, model, cfg.landmarks, detection_threads(cfg, net_threads))
    ocfg = cfg.odometry  # the sweep of the trip's sensor where the settings leave it open
    first = (trip.scan(k) for k in range(min(SWEEP_SCANS, len(trip))))
    sw = choose_sweep(ocfg.sweep_start_deg, ocfg.sweep_deg, trip.root, first, ocfg.deskew)
    update = {"sweep_start_deg": sw.start_deg, "sweep_deg": sw.sweep_deg, "deskew": sw.deskew}
    return Prepared(trip, rmap, fixes, truth, detector, ocfg.model_copy(update=update), sw.source)


def _metrics(
    p: Prepared, run: ScanRun, xyz: np.ndarray, cfg: LocalizationConfig, truth: tuple
) -> dict:
    """The scoring stage (module docstring, 3)."""
    loop = run.loop
    counts = {
        "scans": len(p.trip),
        "empty_scans": run.empty,
        "detections": run.detections,
        "recoveries": loop.recoveries,
        "degenerate_scans": int(loop.degen.sum()),
        "gnss_fixes_given": run.fixes_given,
    }
    args = (p.trip, p.rmap, xyz, loop.edges, truth, run.timing, run.clock, loop.period, counts)
    m = score(*args, cfg.evaluation, spread=loop.spread, odom_dx=loop.odom_dx)
    m["sweep_deg"] = [p.odometry.sweep_start_deg, p.odometry.sweep_deg]  # as deskewed
    m["sweep"] = {"deskew": p.odometry.deskew, "source": p.sweep_source}
    return m


def _estimate_xyz(trip: Trip, run: ScanRun) -> np.ndarray:
    """The estimate (S, 3): the filter's xy at the altitude of the fixes given."""
    return np.column_stack([run.loop.xy, ri.altitude(trip.times, run.rows)])


def write_confidence(path: Path, t: np.ndarray, loop: FilterLoop, info: np.ndarray) -> None:
    """``confidence.csv``: per scan the spread, mass, edge, degeneracy and forward information."""
    rows = ["t,spread_m,mass,edge,degenerate,forward_info"] + [
        f"{a:.6f},{b:.3f},{c:.3f},{e},{int(g)},{i:.4f}"
        for a, b, c, e, g, i in zip(
            t, loop.spread, loop.mass, loop.edges, loop.degen, info, strict=True
        )
    ]
    path.write_text("\n".join(rows) + "\n")


def _write(folder: Path, p: Prepared, run: ScanRun, res: ReplayResult, truth: tuple) -> None:
    """The writing stage's files (module docstring, 4), into ``folder``."""
    from railseg.localization.plot import plot_replay

    times = p.trip.times
    write_tum(folder / "estimate.tum", times, res.xyz, res.heading)
    write_tum(folder / "groundtruth.tum", times, truth[0], truth[1])
    write_confidence(folder / "confidence.csv", times, run.loop, run.info)
    text = json.dumps(res.metrics, indent=1, sort_keys=True) + "\n"
    (folder / "metrics.json").write_text(text)
    plot_replay(folder / "replay.png", p.rmap, res, truth)


def _interrupt(exc: KeyboardInterrupt) -> Interrupted:
    return exc if isinstance(exc, Interrupted) else Interrupted(2)


def replay(
    trip_dir: Path | str,
    out_dir: Path | str,
    map_path: Path | str | None = None,
    landmarks: str = "net",
    model: Path | str | None = None,
    cfg: LocalizationConfig | None = None,
    seed: int = 0,
    progress: bool = True,
    keep_inputs: bool = False,
    rails: RailsConfig | None = None,
    net_threads: int | None = None,
    gnss: str = "all",
    start: tuple[float, float] | str | None = None,
) -> ReplayResult:
    """Localize every scan of a trip and write the outputs into ``out_dir`` (module
    docstring). ``rails``: the rail settings (``classical.rails``: the gauge where the map has
    none, the rail-head test); ``net_threads``: ``net.threads``. With ``keep_inputs``, the
    result keeps what each scan's sensing gave the filter. ``gnss`` (all, first) and ``start``
    ((lat, lon) or "LAT,LON"): :mod:`railseg.localization.replay_inputs`."""
    use = ri.gnss_use(gnss, start)
    cfg, rails = cfg or LocalizationConfig(), rails or RailsConfig()
    trip_dir, out = Path(trip_dir), Path(out_dir)
    mp, mod = (Path(v) if v is not None else None for v in (map_path, model))
    at = [-1]
    try:
        p = prepare(trip_dir, out, mp, landmarks, mod, cfg, net_threads, use)
        hand = ri.hand_start(p.trip, cfg, use)
        period, speed = trip_priors(p.trip.times, p.fixes[0], p.fixes[1])
        if use.mode == "first" or (hand is not None and len(p.fixes[0]) < 2):  # no second fix
            speed = ri.lidar_speed(p.trip, p.odometry, period)
        c = cfg.model_copy(update={"odometry": p.odometry})  # the trip's sweep
        loc = Localizer(
            p.rmap,
            c,
            seed=seed,
            landmarks=p.detector,
            rails=rails,
            period=period,
            start_speed=speed,
        )
        run = run_scans(p.trip, loc, progress, keep_inputs, at, use, hand)
        loop = run.loop
        at[0] = len(p.trip)
        truth = p.truth
        xyz = _estimate_xyz(p.trip, run)
        metrics = _metrics(p, run, xyz, cfg, truth)
        metrics |= ri.start_metrics(use, hand, p.fixes)  # the fixes given, where it started
    except KeyboardInterrupt as exc:
        raise Stopped(
            _interrupt(exc),
            f"{_where(at[0], p if at[0] >= 0 else None)}; nothing was written to {out}",
        ) from None
    res = ReplayResult(p.trip.times, xyz, loop.head, loop.spread, loop.mass, loop.degen, metrics)
    res.inputs = run.kept
    try:
        with atomic_folder(out) as folder:
            _write(folder, p, run, res, truth)
    except KeyboardInterrupt as exc:
        sig = _interrupt(exc)
        if sig.after_commit:
            msg = f"the replay had finished: all {len(OUTPUTS)} outputs were written to {out}"
        else:
            msg = f"stopped while writing; nothing was written to {out}"
        raise Stopped(sig, msg) from None
    res.files = {n: out / n for n in OUTPUTS}
    return res


def _where(k: int, p: Prepared | None) -> str:
    """Where the replay stopped, for the line of an interrupt."""
    if p is None:
        return "stopped before the first scan"
    if k >= len(p.trip):
        return "stopped after the last scan, before writing"
    return f"stopped at scan {k + 1} of {len(p.trip)}"
