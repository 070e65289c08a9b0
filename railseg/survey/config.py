"""The ``run`` settings section: runs over many tiles (the buffer of neighbouring tiles)."""

from __future__ import annotations

from pydantic import Field

from railseg.section import Section


class RunConfig(Section):
    # 20 m, where the issue put it. Against --buffer 0 (bench.speed.scale, bench/results/scale.md):
    # 1.12x wall serially and 1.21x in a one-thread worker on 500 m tiles, 1.44x on 100 m
    # sub-tiles (with the neighbours' 20 m they classify 1.47x the points); 10 m kept the edges
    # as well (seeds 2050 and 2040) at 1.26x on those sub-tiles
    buffer: float = Field(
        20.0, ge=0, le=500, description="m of neighbouring tiles read around a tile (0: off)"
    )
