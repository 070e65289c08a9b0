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
