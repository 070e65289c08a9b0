"""Options and help panels shared by the ``python -m synthetic`` commands."""

from __future__ import annotations

import typer

from synthetic.limits import RANGES

PANEL_OUT = "Output"
PANEL_SCENE = "Scene"
PANEL_SURVEY = "ALS survey"
PANEL_SENSOR = "Sensor and GNSS"


def ranged(name: str) -> str:
    """The documented range of setting ``name`` (synthetic.limits.RANGES), as help text."""
    return RANGES[name].text()


SEED = typer.Option(
    help=f"Seed, {ranged('seed')}: same seed, same bytes. Example: --seed 2026",
    rich_help_panel=PANEL_SCENE,
)
GAUGE = typer.Option(
    help=f"Track gauge (inner rail-head faces), {ranged('gauge')}; default 1.435 (standard). "
    "Example: --gauge 1.668",
    rich_help_panel=PANEL_SCENE,
    show_default=False,
)
OVERWRITE = typer.Option(
    "--overwrite",
    help="Write into a folder that is not empty: first remove the files this command writes "
    "there (and nothing else). Example: --overwrite",
    rich_help_panel=PANEL_OUT,
)
PROGRESS = typer.Option(
    help="Show a progress bar. Example: --no-progress", rich_help_panel=PANEL_OUT
)

PANEL_MAP = "Map and GNSS errors"
MAP_MASTS = typer.Option(
    min=0.0,
    max=1.0,
    help="Share of the masts in map.osm (default 0.92). Example: --map-masts 0.3",
    rich_help_panel=PANEL_MAP,
    show_default=False,
)
MAP_MASTS_MOVED = typer.Option(
    min=0.0,
    max=1.0,
    help="Share of all masts mapped off their place (default 0.06). Example: --map-masts-moved 0.5",
    rich_help_panel=PANEL_MAP,
    show_default=False,
)
MAP_MAST_OFFSET = typer.Option(
    min=0.3,
    max=20.0,
    help="A moved mast is 0.3 m to this far off (default 1-3 m). Example: --map-mast-offset-m 5",
    rich_help_panel=PANEL_MAP,
    show_default=False,
)
MAP_RAIL_OFFSET = typer.Option(
    min=0.0,
    max=10.0,
    help="The mapped rails wander up to this far (default 0.3 m). Example: --map-rail-offset-m 3",
    rich_help_panel=PANEL_MAP,
    show_default=False,
)
GNSS_OUTAGE = typer.Option(
    min=0.0,
    help="No fixes for this many seconds mid-trip (a long tunnel). Example: --gnss-outage-s 120",
    rich_help_panel=PANEL_MAP,
)
GNSS_SIGMA = typer.Option(
    min=0.0,
    max=10.0,
    help="GNSS white noise, 1 sigma (m); drawn (0.02-0.4) if not set. Example: --gnss-sigma-m 1.5",
    rich_help_panel=PANEL_MAP,
    show_default=False,
)
GNSS_BIAS = typer.Option(
    min=0.0,
    max=20.0,
    help="GNSS slow bias, 1 sigma (m); drawn (0.05-0.8) if not set. Example: --gnss-bias-m 2",
    rich_help_panel=PANEL_MAP,
    show_default=False,
)

SENSOR_HEIGHT = typer.Option(
    help="Sensor above rail top (m), between 1.5 and 5; default: the preset's (roof 3.8, cab "
    "front 2.2, behind the windscreen 2.8). Example: --sensor-height-m 2.5",
    rich_help_panel=PANEL_SENSOR,
    show_default=False,
)
SENSOR_PITCH = typer.Option(
    help="Mount pitch (deg, nose up positive), between -20 and 20; the scan is written in the "
    "tilted frame, poses.txt is its pose (default 0). Example: --sensor-pitch-deg -8",
    rich_help_panel=PANEL_SENSOR,
    show_default=False,
)
INTENSITY_CONVENTION = typer.Option(
    help="Stored intensity: float (0-1, default), uint8 (0-255), uint16 (0-65535), "
    "reflectivity (calibrated, 0-100 %, range-independent) or raw (counts falling as 1 / r², "
    "0-65535). Example: --intensity-convention reflectivity",
    rich_help_panel=PANEL_SENSOR,
    show_default=False,
)
MAST_DESIGNS = typer.Option(
    "--mast-designs",
    help="Mast designs to draw from, comma-separated: h_beam, lattice, concrete, portal, "
    "head_span (one name: a held-out-design trip; drawn under --randomise). "
    "Example: --mast-designs lattice",
    rich_help_panel=PANEL_SCENE,
    show_default=False,
)
LOOKALIKES = typer.Option(
    "--lookalikes/--no-lookalikes",
    help="Look-alikes of masts (lamp posts with and without arms, signal gantries, bare trunks, "
    "tall platform lamps); drawn under --randomise unless --no-lookalikes. "
    "Example: --lookalikes",
    rich_help_panel=PANEL_SCENE,
    show_default=False,
)
