"""The lineside figure of synthetic/README.md: a preview tile with every lineside object.

``python -m synthetic.lineside_figure [OUT.png]`` writes one tile with signals, lamp posts,
telegraph and lighting poles, cabinets, a cable trough and lineside vegetation into a temporary
folder and renders it with :func:`synthetic.preview.render` (codes 65-68 get their own colours).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from synthetic import preview
from synthetic.poles import CABINET, POLE, SIGNAL, TROUGH

ALL_ON = dict(
    n_signals=8,
    lamp_posts=True,
    telegraph_line=True,
    n_lighting_poles=4,
    n_cabinets=6,
    cable_trough=True,
    lineside_veg_per_100m=5.0,
    station=True,
    electrified=True,
    electrified_fraction=1.0,
    tunnel=False,
)
COLOURS = {POLE: "#ff7f0e", SIGNAL: "#d62728", CABINET: "#8c564b", TROUGH: "#17becf"}
NAMES = {POLE: "pole (not a mast)", SIGNAL: "signal", CABINET: "cabinet", TROUGH: "cable trough"}


def render_lineside(out: Path | str, seed: int = 7, size: float = 160.0) -> Path:
    """Write the figure to ``out`` (PNG) from tile 0 of ``seed``."""
    from synthetic.tiles import generate_tiles

    with tempfile.TemporaryDirectory() as tmp:
        tile = generate_tiles(
            tmp, tiles=1, seed=seed, size=size, density=30.0, progress=False, scene_overrides=ALL_ON
        )[0]
        saved = dict(preview.COLOURS), dict(preview.NAMES)
        preview.COLOURS.update(COLOURS)
        preview.NAMES.update(NAMES)
        try:
            return Path(preview.render(tile, out, slab=4.0))
        finally:
            for d, old in zip((preview.COLOURS, preview.NAMES), saved, strict=True):
                d.clear()
                d.update(old)


if __name__ == "__main__":
    print(render_lineside(sys.argv[1] if len(sys.argv) > 1 else "synthetic/figures/lineside.png"))
