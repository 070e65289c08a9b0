"""``railseg`` commands for train-LiDAR trips: landmark maps and (with the filter) replays.

Registered on the app by :mod:`railseg.cli`; each command prints a rich table and raises
:class:`~railseg.errors.RailsegError` for bad input (one line, exit 2).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

if TYPE_CHECKING:
    from railseg.config import Settings

_CONFIG = typer.Option(
    "--config", "-c", help="YAML overriding the defaults. Example: -c configs/localization.yaml"
)


def _settings(config: Path | None) -> Settings:
    from railseg.config import load_settings

    return load_settings(config)


def build_landmarks(
    trip: Annotated[
        Path, typer.Argument(help="Trip folder (velodyne/, times.txt, poses or GNSS).")
    ],
    out: Annotated[Path, typer.Argument(help="Landmark map to write: .osm (OSM nodes) or .csv.")],
    source: Annotated[
        str, typer.Option(help="Poses that place the detections: truth (poses.txt) or gnss.")
    ] = "truth",
    config: Annotated[Path | None, _CONFIG] = None,
) -> None:
    """Map the poles of a mapping run. Example: railseg build-landmarks trip/ poles.osm"""
    from railseg.errors import InputError
    from railseg.localization.landmark_map import build_landmarks as build
    from railseg.localization.landmark_map import compare_to_trip

    if source not in ("truth", "gnss"):
        raise InputError(source, "unknown --source; use truth or gnss")
    loc = _settings(config).localization
    lm = build(trip, out, source=source, cfg=loc)
    table = Table(title=Text(f"landmarks of {trip}"), show_header=False)
    table.add_row("poles mapped", str(len(lm.xy)))
    table.add_row("written", Text(str(out)))
    if (trip / "trip.json").is_file():
        cmp = compare_to_trip(lm.xy, trip, loc.landmark_map)
        table.add_row("truth poles", str(cmp["truth"]))
        table.add_row("matched / missing / spurious",
                      f"{cmp['matched']} / {cmp['missing']} / {cmp['spurious']}")  # fmt: skip
        table.add_row("error mean / max (m)", f"{cmp['mean_m']:.3f} / {cmp['max_m']:.3f}")
    Console(highlight=False).print(table)


def register(app: typer.Typer) -> None:
    """Add the trip commands to the ``railseg`` app."""
    app.command("build-landmarks")(build_landmarks)
