"""ALS survey presets and the error-model parameters, each with a typical and a full range.

Three presets (``SURVEYS``): ``helicopter`` (the default: a corridor survey flown along the
track), ``uav`` (lower, slower, denser, along the track) and ``fixed-wing`` (parallel strips on
a random heading, as area surveys such as AHN are flown). :meth:`ALSParams.draw` draws every
parameter from its *typical* range; with ``randomise=True`` from its *full* range, and the
preset itself is drawn when none is named. The table is printed into synthetic/README.md by
:func:`range_rows`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SURVEYS = ("helicopter", "uav", "fixed-wing")
DEFAULT_SURVEY = "helicopter"

#: parameter -> survey -> ((typical lo, hi), (full lo, hi)); "*" applies to every survey.
RANGES: dict[str, dict[str, tuple[tuple[float, float], tuple[float, float]]]] = {
    "altitude": {  # m above the rails
        "helicopter": ((100, 250), (50, 400)),
        "uav": ((40, 100), (30, 150)),
        "fixed-wing": ((300, 1000), (300, 1000)),
    },
    "density": {  # mean first-return pts/m2 over the covered area
        "helicopter": ((30, 70), (10, 120)),
        "uav": ((80, 150), (40, 150)),
        "fixed-wing": ((15, 37), (8, 60)),
    },
    "speed": {  # m/s
        "helicopter": ((20, 35), (15, 45)),
        "uav": ((5, 10), (3, 15)),
        "fixed-wing": ((60, 60), (50, 75)),
    },
    "max_scan_angle": {  # degrees either side of nadir
        "helicopter": ((30, 30), (20, 40)),
        "uav": ((35, 35), (30, 45)),
        "fixed-wing": ((25, 25), (20, 30)),
    },
    "divergence": {  # rad, 1/e2 footprint diameter / range
        "helicopter": ((0.25e-3, 0.5e-3), (0.2e-3, 0.5e-3)),
        "uav": ((0.5e-3, 1.0e-3), (0.3e-3, 1.5e-3)),
        "fixed-wing": ((0.25e-3, 0.5e-3), (0.2e-3, 0.5e-3)),
    },
    "overlap": {  # share of the swath common to neighbouring strips
        "helicopter": ((0.5, 0.8), (0.3, 0.9)),
        "uav": ((0.5, 0.8), (0.3, 0.9)),
        "fixed-wing": ((0.2, 0.6), (0.2, 0.6)),
    },
    "n_strips": {"helicopter": ((2, 2), (1, 3)), "uav": ((2, 2), (1, 3))},  # corridor passes
    "heading_dev_deg": {"*": ((0.0, 1.0), (0.0, 3.0))},  # corridor line vs track heading
    "line_offset": {"*": ((0.0, 5.0), (0.0, 15.0))},  # m, corridor line beside the track
    "wire_gain": {"*": ((3, 6), (2, 8))},
    "range_noise": {"*": ((0.01, 0.02), (0.005, 0.03))},  # m, ranging precision (1 sigma)
    "range_gate": {"*": ((0.5, 0.7), (0.3, 0.9))},  # m, echoes closer than this blend
    "strip_dz": {"*": ((0.02, 0.04), (0.0, 0.05))},  # m, per-strip height offset up to +-
    "strip_dxy": {  # m, per-strip plan offset, magnitude drawn in 0.5-1 x this
        "fixed-wing": ((0.10, 0.15), (0.10, 0.15)),  # 5-15 cm from 300-1000 m
        "helicopter": ((0.04, 0.08), (0.02, 0.12)),  # GNSS/INS dominated at 50-400 m
        "uav": ((0.03, 0.06), (0.02, 0.10)),
    },
    "boresight_deg": {"*": ((0.002, 0.005), (0.0, 0.01))},  # per axis, up to +-
    "intensity_gain": {"*": ((0.05, 0.10), (0.0, 0.15))},  # per-strip gain 1 +- this
}


#: degrees, the range ``randomise`` draws ``ALSParams.look_tilt_deg`` in
LOOK_TILT_DEG = (0.0, 20.0)

#: Return numbering conventions of ALS files (``ALSParams.returns``).
RETURN_CONVENTIONS = ("full", "single", "first_last")


def _range(name: str, survey: str, full: bool) -> tuple[float, float]:
    r = RANGES[name]
    return r.get(survey, r.get("*"))[1 if full else 0]


@dataclass
class ALSParams:
    """One survey: sensor, flight lines and the error model (``errors=False``: ideal)."""

    survey: str = "fixed-wing"
    altitude: float = 600.0  # m above the rails
    density: float = 25.0  # mean first-return points per m2 over the covered area
    max_scan_angle: float = 25.0  # degrees
    overlap: float = 0.3  # fraction of the swath shared by neighbouring strips
    divergence: float = 0.4e-3  # rad; footprint diameter = divergence * range
    flight_heading: float = 0.0  # rad
    speed: float = 60.0  # m/s
    wire_gain: float = 4.0
    range_noise: float = 0.015  # m, ranging precision on a bright surface at normal incidence
    min_separation: float = 1.0  # m between returns of one pulse
    max_returns: int = 5
    noise_rate: float = 2e-5  # isolated noise points per pulse
    line_point: tuple[float, float] | None = None  # corridor: a point of the flight line (local)
    strip_offsets: tuple[float, ...] = ()  # corridor: strip lines, m left of ``line_point``
    errors: bool = True  # footprint mixing, noise by incidence/material, strip errors
    range_gate: float = 0.6  # m; surfaces closer than this in one footprint give one echo
    mix_threshold: float = 0.6  # dominant energy share for a label; below it the echo is 0
    strip_dz: float = 0.03  # m, per-strip height offset drawn in +- this
    strip_dxy: float = 0.10  # m, per-strip plan offset, magnitude drawn in 0.5-1 x this
    boresight_deg: float = 0.003  # per-strip roll, pitch, yaw drawn in +- this
    intensity_gain: float = 0.08  # per-strip intensity gain drawn in 1 +- this
    # material id -> reflectance factor (synthetic.mesh.MATERIALS order); () = all 1: with
    # ``randomise`` each is drawn in exp(+-0.7), so rails may return darker than their ballast
    material_gain: tuple[float, ...] = ()
    # return numbering of the file: "full" (every echo, r of n), "single" (every point 1 of 1:
    # a survey that numbers no returns) or "first_last" (only the first and last echo kept)
    returns: str = "full"
    # forward/backward look of the scan plane, degrees: 0 looks straight down across the
    # track (every default survey); above 0 each pulse looks ahead, down or back by this
    # (scanners that look forward and back, or oblique ones, sample masts' sides more).
    # Drawn in 0-20 with ``randomise``
    look_tilt_deg: float = 0.0

    @classmethod
    def draw(
        cls,
        rng: np.random.Generator,
        *,
        survey: str | None = None,
        randomise: bool = False,
        track_heading: float | None = None,
        track_point: tuple[float, float] | None = None,
        **overrides,
    ) -> ALSParams:
        """Draw a survey of preset ``survey`` (default helicopter; drawn if ``randomise``).

        Typical ranges by default, the full documented ranges with ``randomise``. Corridor
        presets fly along ``track_heading`` through ``track_point`` (local); without them they
        fall back to strips over the whole tile.
        """
        if survey is None:
            survey = str(rng.choice(SURVEYS)) if randomise else DEFAULT_SURVEY
        if survey not in SURVEYS:
            raise ValueError(f"survey must be one of {', '.join(SURVEYS)} (got {survey!r})")

        def u(name: str) -> float:
            return float(rng.uniform(*_range(name, survey, randomise)))

        d: dict = {"survey": survey}
        for name in ("altitude", "density", "speed", "max_scan_angle", "divergence", "overlap"):
            d[name] = u(name)
        d["flight_heading"] = float(rng.uniform(-np.pi, np.pi))
        for name in ("wire_gain", "range_noise", "range_gate", "strip_dz", "strip_dxy"):
            d[name] = u(name)
        d["boresight_deg"] = u("boresight_deg")
        d["intensity_gain"] = u("intensity_gain")
        if randomise:  # drawn last: the draws above stay those of earlier versions
            d["material_gain"] = tuple(float(g) for g in np.exp(rng.uniform(-0.7, 0.7, 16)))
            d["returns"] = str(rng.choice(RETURN_CONVENTIONS))
            d["look_tilt_deg"] = float(rng.uniform(*LOOK_TILT_DEG))
        m = {**d, **overrides}
        if survey != "fixed-wing" and track_heading is not None and track_point is not None:
            lo, hi = _range("n_strips", survey, randomise)
            n = int(rng.integers(int(lo), int(hi) + 1))
            dev = np.radians(u("heading_dev_deg")) * rng.choice([-1.0, 1.0])
            side = u("line_offset") * rng.choice([-1.0, 1.0])
            step = 2 * m["altitude"] * np.tan(np.radians(m["max_scan_angle"])) * (1 - m["overlap"])
            line = {
                "flight_heading": float(track_heading + dev),
                "line_point": tuple(float(v) for v in track_point),
                "strip_offsets": tuple(float(side + (k - (n - 1) / 2) * step) for k in range(n)),
            }
            m = {**m, **line, **overrides}
        return cls(**m)


def range_rows() -> list[str]:
    """Markdown rows ``| parameter | survey | typical | full (--randomise) |``."""
    rows = []
    for name, per in RANGES.items():
        for survey, (typ, full) in per.items():
            fmt = lambda r: f"{r[0]:g}-{r[1]:g}"  # noqa: E731
            rows.append(
                f"| {name} | {survey if survey != '*' else 'all'} | {fmt(typ)} | {fmt(full)} |"
            )
    return rows
