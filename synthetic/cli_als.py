"""``python -m synthetic als``: labelled ALS tiles."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from synthetic.cli_options import (
    GAUGE,
    OVERWRITE,
    PANEL_OUT,
    PANEL_SCENE,
    PANEL_SURVEY,
    PROGRESS,
    SEED,
    ranged,
)
from synthetic.limits import check


class Survey(StrEnum):
    helicopter = "helicopter"
    uav = "uav"
    fixed_wing = "fixed-wing"


class Returns(StrEnum):  # synthetic.survey.RETURN_CONVENTIONS
    full = "full"
    single = "single"
    first_last = "first_last"


def als_overrides(look_tilt: float | None, returns: Returns | None) -> dict | None:
    """The survey settings given on the command line (None: every one drawn)."""
    ov: dict = {}
    if look_tilt is not None:
        ov["look_tilt_deg"] = float(look_tilt)
    if returns is not None:
        ov["returns"] = returns.value
    return ov or None


def als(
    outdir: Annotated[Path, typer.Argument(help="Folder for the tiles. Example: out/als")],
    tiles: Annotated[
        int,
        typer.Option(
            help=f"Number of tiles, {ranged('tiles')}. Example: --tiles 4",
            rich_help_panel=PANEL_OUT,
        ),
    ] = 1,
    seed: Annotated[int, SEED] = 0,
    start: Annotated[
        int,
        typer.Option(
            help=f"Index of the first tile, {ranged('start')}. Example: --start 10",
            rich_help_panel=PANEL_OUT,
        ),
    ] = 0,
    size: Annotated[
        float,
        typer.Option(
            help=f"Tile edge, {ranged('size')}. Example: --size 100", rich_help_panel=PANEL_SURVEY
        ),
    ] = 200.0,
    density: Annotated[
        float | None,
        typer.Option(
            help=f"Mean ALS density over the covered area, {ranged('density')}; drawn from the "
            "survey's range if not set (helicopter 30-70). Example: --density 30",
            rich_help_panel=PANEL_SURVEY,
            show_default=False,
        ),
    ] = None,
    survey: Annotated[
        Survey | None,
        typer.Option(
            help="helicopter: corridor flight along the track, 50-400 m (default); uav: 30-150 m, "
            "denser; fixed-wing: strips at 300-1000 m on a random heading. Example: --survey uav",
            rich_help_panel=PANEL_SURVEY,
            show_default=False,
        ),
    ] = None,
    look_tilt: Annotated[
        float | None,
        typer.Option(
            help=f"Forward and backward look of the scanner, {ranged('look-tilt')}: each "
            "pulse looks ahead, down or back by this (more points on the sides of masts); "
            "0 unless --randomise draws it (0-20). Example: --look-tilt 15",
            rich_help_panel=PANEL_SURVEY,
            show_default=False,
        ),
    ] = None,
    returns: Annotated[
        Returns | None,
        typer.Option(
            help="Return numbering of the files: full (every echo, r of n), single (every "
            "point 1 of 1) or first_last (only the first and last echo kept); full unless "
            "--randomise draws it. Example: --returns single",
            rich_help_panel=PANEL_SURVEY,
            show_default=False,
        ),
    ] = None,
    ideal: Annotated[
        bool,
        typer.Option(
            "--ideal",
            help="ALS error model off: no footprint mixing, strip offsets, boresight or "
            "gain; constant range noise. Example: --ideal",
            rich_help_panel=PANEL_SURVEY,
        ),
    ] = False,
    randomise: Annotated[
        bool,
        typer.Option(
            "--randomise",
            help="Draw every survey, sensor and error parameter (and the survey "
            "itself, if not given) across its full documented range. Example: --randomise",
            rich_help_panel=PANEL_SURVEY,
        ),
    ] = False,
    tracks: Annotated[
        int | None,
        typer.Option(
            help=f"Parallel tracks, {ranged('tracks')}; drawn if not set. Example: --tracks 2",
            rich_help_panel=PANEL_SCENE,
            show_default=False,
        ),
    ] = None,
    gauge: Annotated[float | None, GAUGE] = None,
    mast_designs: Annotated[
        str | None,
        typer.Option(
            "--mast-designs",
            help="Draw each mast's design from these, comma-separated, equally weighted: "
            "h_beam, lattice, concrete, portal, head_span (unset: one mast type per tile). "
            "Example: --mast-designs concrete,lattice",
            rich_help_panel=PANEL_SCENE,
            show_default=False,
        ),
    ] = None,
    ground_preclassified: Annotated[
        bool,
        typer.Option(
            "--ground-preclassified",
            help="The input copy has ground as 2 and the rest as 1. "
            "Example: --ground-preclassified",
            rich_help_panel=PANEL_OUT,
        ),
    ] = False,
    las: Annotated[
        bool,
        typer.Option(
            "--las", help="Write .las instead of .laz. Example: --las", rich_help_panel=PANEL_OUT
        ),
    ] = False,
    overwrite: Annotated[bool, OVERWRITE] = False,
    progress: Annotated[bool, PROGRESS] = True,
) -> None:
    """Write labelled ALS tiles: truth, stripped input, drawn parameters.

    Example: python -m synthetic als out/als --tiles 4 --seed 0 --density 30
    """
    for name, value in (
        ("tiles", tiles),
        ("seed", seed),
        ("start", start),
        ("size", size),
        ("density", density),
        ("tracks", tracks),
        ("gauge", gauge),
        ("look-tilt", look_tilt),
    ):
        check(name, value)
    from synthetic import mast_designs as md

    md.check_option(mast_designs)
    from synthetic.tiles import generate_tiles

    paths = generate_tiles(
        outdir,
        tiles=tiles,
        seed=seed,
        start=start,
        size=size,
        density=density,
        n_tracks=tracks,
        gauge=gauge,
        ground_preclassified=ground_preclassified,
        laz=not las,
        progress=progress,
        overwrite=overwrite,
        survey=survey.value if survey else None,
        ideal=ideal,
        randomise=randomise,
        als_overrides=als_overrides(look_tilt, returns),
        mast_designs=mast_designs,
    )
    print(f"wrote {len(paths)} files to {outdir}")
