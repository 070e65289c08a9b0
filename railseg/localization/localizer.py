"""A streaming localizer: scans and GNSS fixes in as they come, one estimate per scan out.

:class:`Localizer` holds the rail map, the filter and the sensing (odometry, pole detection,
the neighbour tracks and the bend in view; :class:`~railseg.localization.replay_scans.Sensing`,
:class:`~railseg.localization.filterloop.FilterLoop`) and no file or trip folder, so a ROS2
node or any other loop can feed it. ``railseg replay`` is a loop over :meth:`Localizer.step`
that reads the trip's scans and passes each scan the fixes that are due by its time.

Bad input raises :class:`railseg.errors.RailsegError` (mostly its subclass
:class:`~railseg.errors.InputError`) with a one-line message, as the command line reports it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from time import perf_counter
from typing import TYPE_CHECKING, Any

import numpy as np

from railseg.classical.config import RailsConfig
from railseg.errors import InputError, RailsegError
from railseg.localization.config import LocalizationConfig
from railseg.localization.estimate import LocalizerEstimate
from railseg.localization.filterloop import FilterLoop, Sensed
from railseg.localization.fix_checks import check_near
from railseg.localization.frame import Frame
from railseg.localization.landmarks import PoleDetector, make_detector
from railseg.localization.mcl import Estimate, RailMcl
from railseg.localization.railmap import RailMap
from railseg.localization.replay_inputs import scan_speed
from railseg.localization.replay_scans import Sensing, check_fix_rows, check_scan
from railseg.localization.sweep import choose_sweep
from railseg.threads import available_cores, onnx_threads

if TYPE_CHECKING:
    from railseg.config import Settings

#: GNSS fixes as :meth:`Localizer.step` takes them: one ``(t, x, y, std_m[, z])`` (local frame,
#: s and m) or rows of them, as a sequence or an (F, 4) / (F, 5) array
Fixes = np.ndarray | Sequence[float] | Sequence[Sequence[float]]


def detection_threads(cfg: LocalizationConfig, requested: int | None) -> int:
    """onnxruntime threads of the scan network: ``net.threads`` (``requested``) when set, else
    the cores less the ICP threads when the detection runs beside odometry (two cores: one)."""
    icp = cfg.odometry.threads or available_cores()  # 0: ICP takes every core
    return onnx_threads(requested, 0, icp if cfg.landmarks.beside_odometry else 0)


def _railmap(
    rmap: RailMap | Path | str, frame: Frame | Path | str | int | None, cfg: LocalizationConfig
) -> RailMap:
    if isinstance(rmap, RailMap):
        return rmap
    if not isinstance(rmap, str | Path):
        raise RailsegError(
            f"map must be a RailMap or an OSM map's path (got {type(rmap).__name__})"
        )
    if frame is None:
        raise InputError(rmap, "an OSM map needs frame= (a Frame, frame.json or an EPSG code)")
    return RailMap.from_osm(rmap, frame, cfg.railmap)


def _positive(name: str, v: float | None, zero_ok: bool) -> float | None:
    if v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise RailsegError(f"{name} must be a number (got {v!r})") from None
    if not math.isfinite(f) or f < 0 or (f == 0 and not zero_ok):
        raise RailsegError(f"{name} must be {'>= 0' if zero_ok else '> 0'} (got {v!r})")
    return f


class Localizer:
    """Localize a train scan by scan on a rail map (module docstring).

    ``map``: a :class:`~railseg.localization.railmap.RailMap` (in the local frame), or the
    path of an OSM map with ``frame`` (a Frame, a ``frame.json`` path or an EPSG code).
    ``config``: the ``localization`` settings (a ``LocalizationConfig``), or the whole
    settings (``railseg.Settings``, a YAML path as ``-c`` takes, or a dict: their
    ``localization``, and ``classical.rails`` and ``net.threads`` where ``rails`` and
    ``net_threads`` are not given); defaults where None. An odometry sweep left null is the
    default one (no trip folder is read). ``landmarks``: ``"net"`` (the scan
    network, ``model`` or the shipped one, ``net_threads`` onnxruntime threads), ``"classical"``
    or any object with ``detect(scan) -> Detections``. ``rails``: ``classical.rails`` (the
    gauge where the map has none). ``seed``: the filter's; the same seed and input give the
    same estimates. ``period`` (s) and ``start_speed`` (m/s): known beforehand (the replay
    passes its trip's, :func:`~railseg.localization.filterloop.trip_priors`), or None: the
    period is the median of the latest scan time differences (0.1 s before the second scan),
    the start speed the median speed between the good fixes received within 3 s of the first
    by the first scan the filter runs on; with one fix, the LiDAR's between its first two scans
    (:func:`.replay_inputs.scan_speed`, as the replay's ``--gnss first``). Detection runs in a
    thread beside ICP (``landmarks.beside_odometry``): :meth:`close` it, or use ``with``.

    Example::

        with Localizer("map.osm", frame="frame.json", landmarks="classical") as loc:
            for scan, t, fixes in sensor_stream():  # scan (N, 4) float32, fixes or None
                est = loc.step(scan, t, gnss=fixes)
                if est.started:
                    publish(est.pose, est.edge, est.along_m, est.spread_m)
    """

    def __init__(
        self,
        map: RailMap | Path | str,  # noqa: A002 - the name of the documented interface
        config: LocalizationConfig | Settings | Path | str | Mapping[str, Any] | None = None,
        *,
        frame: Frame | Path | str | int | None = None,
        seed: int = 0,
        landmarks: str | PoleDetector = "net",
        model: Path | str | None = None,
        rails: RailsConfig | None = None,
        net_threads: int | None = None,
        period: float | None = None,
        start_speed: float | None = None,
    ) -> None:
        if isinstance(config, LocalizationConfig):
            cfg = config
        else:
            from railseg.config import as_settings

            settings = as_settings(config)
            cfg = settings.localization
            rails = rails or settings.classical.rails
            net_threads = net_threads if net_threads is not None else settings.net.threads
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise RailsegError(f"seed must be a whole number >= 0 (got {seed!r})")
        period = _positive("period", period, zero_ok=False)
        speed = _positive("start_speed", start_speed, zero_ok=True)
        self.map = _railmap(map, frame, cfg)
        ocfg = cfg.odometry
        #: the sweep is measured on the first scan with points where the settings leave it open
        self._sweep_given = (ocfg.sweep_start_deg, ocfg.sweep_deg)
        self._sweep_open = ocfg.deskew and None in self._sweep_given
        sw = choose_sweep(ocfg.sweep_start_deg, ocfg.sweep_deg, None, [], ocfg.deskew)
        #: where the sweep the scans are deskewed with came from (:class:`.sweep.SweepChoice`)
        self.sweep_source = "to be measured on the first scan" if self._sweep_open else sw.source
        ocfg = ocfg.model_copy(update={"sweep_start_deg": sw.start_deg, "sweep_deg": sw.sweep_deg})
        self.config = cfg.model_copy(update={"odometry": ocfg})
        self.rails = rails or RailsConfig()
        if isinstance(landmarks, str):
            threads = detection_threads(cfg, net_threads)
            landmarks = make_detector(landmarks, model, cfg.landmarks, threads)
        elif not callable(getattr(landmarks, "detect", None)):
            raise RailsegError("landmarks must be net, classical or an object with detect(scan)")
        mcl = RailMcl(self.map, cfg.filter, cfg.measure, int(seed), cfg.tracks_seen, cfg.bend)
        #: the filter's side; its arrays hold every estimate so far
        self.loop = FilterLoop(mcl, cfg, period, speed)
        #: the sensing; its ``timing`` adds up each stage's seconds
        self.sensing = Sensing(cfg, ocfg, landmarks, self.rails)
        #: what the last scan's sensing gave the filter (None before the first)
        self.sensed: Sensed | None = None
        self._t, self._t_fix, self._z = -math.inf, -math.inf, math.nan
        self._edge, self._closed = -1, False
        #: the LiDAR's start speed is due (a filter started on one fix, no speed given), and
        #: the first scan with points and its time, kept for it
        self._speed_due, self._first = False, None

    def close(self) -> None:
        """Stop the detection thread; a closed Localizer takes no more scans.

        Example::

            loc.close()
        """
        self._closed = True
        self.sensing.close()

    def __enter__(self) -> Localizer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _take_fixes(self, gnss: Fixes) -> None:
        rows = check_fix_rows(gnss)
        t = rows[:, 0]
        bad = np.flatnonzero(np.diff(np.r_[self._t_fix, t]) <= 0)
        if len(bad):
            raise InputError("gnss", f"GNSS times are not strictly increasing (t={t[bad[0]]:g})")
        self._t_fix = float(t[-1])
        if np.isfinite(rows[:, 4]).any():
            self._z = float(rows[np.isfinite(rows[:, 4]), 4][-1])
        good = rows[:, 3] <= self.config.measure.gnss_max_std_m
        self.loop.add_fixes(t[good], rows[good, 1:3], rows[good, 3])

    def _check_time(self, t: float) -> float:
        try:
            tf = float(t)
        except (TypeError, ValueError):
            raise InputError("t", f"the scan time {t!r} is not a number") from None
        if not math.isfinite(tf):
            raise InputError("t", "the scan time is NaN or infinite")
        if tf <= self._t:
            raise InputError("t", f"scan times not strictly increasing ({tf:g} after {self._t:g})")
        return tf

    def step(self, scan: np.ndarray, t: float, gnss: Fixes | None = None) -> LocalizerEstimate:
        """Localize one scan: ``scan`` (N, 4) float32 x, y, z, intensity in the sensor frame,
        or (N, 3) (intensity 0; N may be 0); ``t`` its time (s), later than the previous
        scan's; ``gnss`` None, or the fixes that arrived since the previous step: one
        ``(t, x, y, std_m)`` or ``(t, x, y, std_m, z)`` in the local frame, or an (F, 4) / (F, 5)
        array of them, later than those before. Fixes reporting a larger std_m than
        ``measure.gnss_max_std_m`` are not used; a fix is used at the first scan at or after
        its time. The filter starts at the first good fix received (whatever its time); the
        scans before it are not used and their estimates have ``started`` False.

        Example::

            est = loc.step(scan, 12.3, gnss=(12.25, 105.2, -3.1, 0.8))
            if est.started and est.spread_m < 5.0:
                print(est.edge, est.along_m, est.direction)
        """
        if self._closed:
            raise RailsegError("the Localizer is closed")
        tf = self._check_time(t)
        pts = check_scan(scan, tf)
        if gnss is not None:
            self._take_fixes(gnss)
        t_prev, self._t, loop = self._t, tf, self.loop
        if not loop.started:
            if not len(loop.ft):
                return self._unstarted(tf)
            check_near(self.map, loop.fxy[0])
            self._speed_due = loop.speed is None and len(loop.ft) < 2
            loop.start()
            self._edge = int(self.map.nearest(loop.fxy[0])[0][0])  # until the filter has one
        if self._sweep_open and len(pts):
            self._measure_sweep(pts)
        if self._speed_due and len(pts):
            self._lidar_start_speed(pts, tf, tf - t_prev)
        gauge = self.map.gauge_of(self._edge, self.rails.gauge)
        sensed = self.sensing.sense(pts, loop.motion, gauge)
        t0 = perf_counter()
        est = loop.step(tf, sensed)
        self.sensing.timing["filter"] += perf_counter() - t0
        self._edge, self.sensed = int(est.edge), sensed
        return self._estimate(tf, est, sensed)

    def _lidar_start_speed(self, pts: np.ndarray, t: float, dt: float) -> None:
        """A filter started on one fix has no speed to start with: the second scan's is the
        LiDAR's (:func:`.replay_inputs.scan_speed` against the first), as ``railseg replay``
        takes it for ``--gnss first``; ICP's guess for that scan (``dt`` after the one before)
        and the assumed motion."""
        if self._first is None:
            self._first = (pts, t)
            return
        first, t0 = self._first
        v = scan_speed(first, pts, self.config.odometry, t - t0)
        self.loop.motion = (v * dt, 0.0, 0.0)
        self.loop.v_est, self._speed_due, self._first = self.loop.motion[0], False, None

    def _measure_sweep(self, pts: np.ndarray) -> None:
        """The sweep of the first scan with points (:func:`.sweep.choose_sweep`), kept."""
        sw = choose_sweep(*self._sweep_given, None, [pts], True)
        update = {"sweep_start_deg": sw.start_deg, "sweep_deg": sw.sweep_deg, "deskew": sw.deskew}
        self.sensing.ocfg = self.sensing.ocfg.model_copy(update=update)
        self.config = self.config.model_copy(update={"odometry": self.sensing.ocfg})
        self._sweep_open, self.sweep_source = False, sw.source

    def _estimate(self, t: float, est: Estimate, sensed: Sensed) -> LocalizerEstimate:
        m, e = self.map, int(est.edge)
        xy, heading = np.array(est.xy, np.float64), float(est.heading)
        frac, _ = m.project_onto(xy, e)
        forward = float(m.pose(np.array([e]), np.array([frac]))[1][0])
        d = 1 if math.cos(heading - forward) >= 0 else -1
        fi = math.nan if sensed.step is None else float(sensed.step.forward_info)
        along, spread, mass = frac * float(m.length[e]), float(est.spread_m), float(est.mass)
        return LocalizerEstimate(
            t,
            True,
            xy,
            self._z,
            heading,
            e,
            frac,
            along,
            d,
            spread,
            mass,
            self.loop.degenerate,
            bool(est.recovered),
            len(sensed.det),
            fi,
        )

    def _unstarted(self, t: float) -> LocalizerEstimate:
        nan = math.nan
        xy = np.full(2, nan)
        return LocalizerEstimate(
            t, False, xy, self._z, nan, -1, nan, nan, 0, nan, 0.0, True, False, 0, nan
        )
