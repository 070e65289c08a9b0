"""``python -m synthetic {als,preview,trip}``: write labelled ALS tiles, preview them, trips."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from synthetic.cliutil import non_negative_int, positive_float, positive_int, run_clean


def _als(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m synthetic als",
        description="Write labelled airborne LiDAR tiles (truth, stripped input, parameters).",
        epilog="example: python -m synthetic als out/als --tiles 4 --seed 0 --density 30",
    )
    ap.add_argument("outdir", type=Path)
    ap.add_argument("--tiles", type=positive_int, default=1, help="number of tiles (default 1)")
    ap.add_argument("--seed", type=int, default=0, help="same seed, same bytes")
    ap.add_argument("--start", type=non_negative_int, default=0, help="index of the first tile")
    ap.add_argument(
        "--size", type=positive_float, default=200.0, help="tile edge in m (default 200)"
    )
    ap.add_argument(
        "--density", type=positive_float, default=None, help="pts/m2; drawn 15-37 if unset"
    )
    ap.add_argument("--tracks", type=int, default=None, choices=[1, 2, 3, 4])
    ap.add_argument("--ground-preclassified", action="store_true",
                    help="input copy has ground as 2 and the rest as 1")  # fmt: skip
    ap.add_argument("--las", action="store_true", help="write .las instead of .laz")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    from synthetic.als import generate_tiles

    paths = generate_tiles(
        a.outdir, tiles=a.tiles, seed=a.seed, start=a.start, size=a.size, density=a.density,
        n_tracks=a.tracks, ground_preclassified=a.ground_preclassified, laz=not a.las,
        progress=not a.no_progress,
    )  # fmt: skip
    print(f"wrote {len(paths)} files to {a.outdir}")
    return 0


def _preview(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m synthetic preview",
        description="Render a top view and a cross section coloured by class (PNG).",
        epilog="example: python -m synthetic preview out/als/tile_000.laz -o tile_000.png",
    )
    ap.add_argument("tile", type=Path, help="a truth tile (tile_XXX.laz)")
    ap.add_argument("-o", "--out", type=Path, default=None, help="PNG (default: beside the tile)")
    ap.add_argument("--slab", type=positive_float, default=2.0, help="cross-section thickness in m")
    a = ap.parse_args(argv)
    from synthetic.preview import render

    out = render(a.tile, a.out, slab=a.slab)
    print(f"wrote {out}")
    return 0


def _trip(argv: list[str]) -> int:
    # The train-LiDAR trip writer registers here: synthetic.trip.cli_trip(argv) -> exit code.
    try:
        from synthetic.trip import cli_trip
    except ImportError as exc:
        print(f"trip: not available ({exc})")
        return 1
    return cli_trip(argv)


COMMANDS = {"als": _als, "preview": _preview, "trip": _trip}


def main(argv: list[str] | None = None) -> int:
    """Dispatch to a subcommand; ``--help`` lists them."""
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in COMMANDS:
        print("usage: python -m synthetic {als,preview,trip} ... (add --help to a command)")
        print("example: python -m synthetic als out/als --tiles 2 --seed 0")
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    return run_clean(COMMANDS[argv[0]], argv[1:])


if __name__ == "__main__":
    sys.exit(main())
