"""Helpers shared by ``bench/scale.py`` and its parts: synthetic tile folders, timed runs."""

from __future__ import annotations

import os
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def gen_tiles(folder: Path, tiles: int, size: float, seed: int, density: float | None) -> Path:
    """Synthetic tiles in ``folder`` (kept when complete) and a folder of their inputs only."""
    from synthetic.als import generate_tiles

    if not (folder / f"tile_{tiles - 1:03d}_input.laz").is_file():
        generate_tiles(folder, tiles, seed, size=size, density=density, overwrite=True)
    inputs = folder.with_name(folder.name + "_inputs")
    if len(list(inputs.glob("*.laz"))) != tiles:
        shutil.rmtree(inputs, ignore_errors=True)
        inputs.mkdir()
        for k in range(tiles):
            os.link(folder / f"tile_{k:03d}_input.laz", inputs / f"tile_{k:03d}.laz")
    return inputs


def timed(inp: Path, out: Path, **kw: object) -> tuple[float, object]:
    """Wall seconds of ``railseg segment inp out`` in this process (fresh output folder)."""
    from railseg.run import run_cli

    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    report = run_cli(inp, out, progress=False, **kw)
    return time.perf_counter() - t0, report
