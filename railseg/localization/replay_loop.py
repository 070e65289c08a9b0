"""The per-scan stage of a replay: a trip's scans, in order, through the streaming
:class:`~railseg.localization.localizer.Localizer`, each with the fixes due by its time
(:func:`run_scans`), and what the stage gave (:class:`ScanRun`)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from railseg.localization import replay_inputs as ri
from railseg.localization.filterloop import FilterLoop, Sensed
from railseg.localization.localizer import Localizer
from railseg.localization.replay_inputs import Fixes, GnssUse
from railseg.localization.trip_io import Trip


@dataclass
class ScanRun:
    """What the per-scan stage gave: the filter's arrays (in ``loop``) and the counts."""

    loop: FilterLoop
    info: np.ndarray  # (S,) the odometry's forward information, NaN for an empty scan
    timing: dict[str, float]
    clock: tuple[float, float]  # wall and CPU seconds of the loop
    empty: int = 0
    detections: int = 0
    kept: list[Sensed] = field(default_factory=list)
    rows: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))  # the fixes given
    fixes_given: int = 0  # good ones


def _progress(n: int, enabled: bool) -> range:
    """Rich progress over the scans, or a plain range."""
    if not enabled:
        return range(n)
    from rich.progress import track

    return track(range(n), description="replaying scans", transient=True)


def run_scans(
    trip: Trip,
    loc: Localizer,
    progress: bool,
    keep_inputs: bool,
    at: list[int],
    use: GnssUse | None = None,
    start: Fixes | None = None,
) -> ScanRun:
    """Every scan of ``trip`` in order through ``loc`` (closed at the end), each with the fixes
    of ``use`` (all) due by its time, the filter started at ``start`` (a start by hand) where
    given; ``at[0]`` is the scan being worked on (for the line of an interrupt). With
    ``keep_inputs``, what each scan's sensing gave is kept."""
    s, max_std = len(trip), loc.config.measure.gnss_max_std_m
    rows, due = ri.fed_rows(trip, max_std, use or GnssUse())
    run = ScanRun(loc.loop, np.zeros(s), loc.sensing.timing, (0.0, 0.0), rows=rows)
    if start is not None:  # queued first: the filter starts there (its std is not gated)
        loc.loop.add_fixes(*start)
    wall0, cpu0, done = time.perf_counter(), time.process_time(), 0
    try:
        for k in _progress(s, progress):
            at[0] = k
            t0 = time.perf_counter()
            scan = trip.scan(k)
            run.timing["read"] += time.perf_counter() - t0
            fixes, done = (rows[done : due[k]] if due[k] > done else None), due[k]
            run.fixes_given += 0 if fixes is None else int((fixes[:, 3] <= max_std).sum())
            est = loc.step(scan, trip.times[k], fixes)
            run.info[k] = est.forward_info
            run.empty += len(scan) == 0
            run.detections += est.poles
            if keep_inputs:
                run.kept.append(loc.sensed)
    finally:
        loc.close()
    run.clock = (time.perf_counter() - wall0, time.process_time() - cpu0)
    return run
